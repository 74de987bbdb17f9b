//! Walls as a scenario file writes them: a path of points joined by
//! straight segments and circular arcs.
//!
//! ```toml
//! path = [
//!   [-20.0, 60.0],                         # the start
//!   [-20.0, 12.0],                         # a straight segment to here
//!   { centre = [-8.0, 12.0], angle = 1.5708 },   # an arc around centre, counter-clockwise by angle
//!   [0.0, 0.0],                            # a segment from the arc's end
//! ]
//! ```

use std::fmt;

use glam::DVec2;
use serde::de::{self, Deserializer, MapAccess, SeqAccess, Visitor};
use serde::{Deserialize, Serialize, Serializer};

use super::Primitive;
use crate::error::FieldError;

/// A point written `[x, y]`: exactly two numbers (TOML would silently
/// drop a third into a fixed-size array).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Xy(pub DVec2);

impl Serialize for Xy {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        [self.0.x, self.0.y].serialize(s)
    }
}

struct XyVisitor;

impl<'de> Visitor<'de> for XyVisitor {
    type Value = Xy;

    fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
        write!(f, "a point [x, y]")
    }

    fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<Xy, A::Error> {
        let mut v = Vec::new();
        while let Some(x) = seq.next_element::<f64>()? {
            v.push(x);
        }
        match v[..] {
            [x, y] if x.is_finite() && y.is_finite() => Ok(Xy(DVec2::new(x, y))),
            [_, _] => Err(de::Error::custom(format!(
                "expected a point [x, y] of finite numbers, got [{}, {}]",
                v[0], v[1]
            ))),
            _ => Err(de::Error::custom(format!(
                "expected a point [x, y], got {} numbers",
                v.len()
            ))),
        }
    }
}

impl<'de> Deserialize<'de> for Xy {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        d.deserialize_seq(XyVisitor)
    }
}

/// One step of a [`Path`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum PathStep {
    /// `[x, y]`: a straight segment to this point (the first step is the
    /// start).
    To(DVec2),
    /// `{ centre = [x, y], angle = a }`: an arc around `centre`, from the
    /// current point, turning by `angle` radians (positive:
    /// counter-clockwise).
    Arc {
        /// Centre of the circle.
        centre: DVec2,
        /// Signed angle turned.
        angle: f64,
    },
}

impl Serialize for PathStep {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        use serde::ser::SerializeMap;
        match self {
            PathStep::To(p) => Xy(*p).serialize(s),
            PathStep::Arc { centre, angle } => {
                let mut m = s.serialize_map(Some(2))?;
                m.serialize_entry("centre", &Xy(*centre))?;
                m.serialize_entry("angle", angle)?;
                m.end()
            }
        }
    }
}

struct StepVisitor;

impl<'de> Visitor<'de> for StepVisitor {
    type Value = PathStep;

    fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
        write!(
            f,
            "a point [x, y] or an arc {{ centre = [x, y], angle = radians }}"
        )
    }

    fn visit_seq<A: SeqAccess<'de>>(self, seq: A) -> Result<PathStep, A::Error> {
        XyVisitor.visit_seq(seq).map(|p| PathStep::To(p.0))
    }

    fn visit_map<A: MapAccess<'de>>(self, mut map: A) -> Result<PathStep, A::Error> {
        let (mut centre, mut angle) = (None, None);
        while let Some(key) = map.next_key::<String>()? {
            match key.as_str() {
                "centre" => centre = Some(map.next_value::<Xy>()?.0),
                "angle" => angle = Some(map.next_value::<f64>()?),
                other => {
                    return Err(de::Error::custom(format!(
                        "unknown field `{other}` of an arc, expected `centre` and `angle`"
                    )));
                }
            }
        }
        match (centre, angle) {
            (Some(centre), Some(angle)) => Ok(PathStep::Arc { centre, angle }),
            (None, _) => Err(de::Error::custom("an arc needs `centre = [x, y]`")),
            (_, None) => Err(de::Error::custom(
                "an arc needs `angle` (radians turned around the centre, positive counter-clockwise)",
            )),
        }
    }
}

impl<'de> Deserialize<'de> for PathStep {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        d.deserialize_any(StepVisitor)
    }
}

/// Points joined by straight segments and circular arcs; the first step is
/// the start point.
///
/// ```
/// use discflow_core::geometry::{Path, Primitive};
///
/// let path: Path = discflow_core::toml::from_str::<toml::Table>(
///     "p = [[0.0, 2.0], [0.0, 1.0], { centre = [1.0, 1.0], angle = 1.5707963267948966 }]",
/// ).unwrap()["p"].clone().try_into().unwrap();
/// let prims = path.primitives(false).unwrap();
/// assert!(matches!(prims[0], Primitive::Segment(_)) && matches!(prims[1], Primitive::Arc(_)));
/// assert!((path.end().unwrap() - discflow_core::DVec2::new(1.0, 0.0)).length() < 1e-12);
/// ```
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(transparent)]
pub struct Path(pub Vec<PathStep>);

impl Path {
    /// A path of straight segments through `points`.
    pub fn polyline(points: &[DVec2]) -> Self {
        Path(points.iter().map(|p| PathStep::To(*p)).collect())
    }

    /// The start point.
    pub fn start(&self) -> Option<DVec2> {
        match self.0.first()? {
            PathStep::To(p) => Some(*p),
            PathStep::Arc { .. } => None,
        }
    }

    /// The end point (after the last step).
    pub fn end(&self) -> Option<DVec2> {
        let mut at = self.start()?;
        for step in &self.0[1..] {
            at = match *step {
                PathStep::To(p) => p,
                PathStep::Arc { centre, angle } => rotate(at, centre, angle),
            };
        }
        Some(at)
    }

    /// The path as primitives, in order; `closed` adds a segment from the
    /// end back to the start. The error names the step (`"3"`: the fourth).
    pub fn primitives(&self, closed: bool) -> Result<Vec<Primitive>, FieldError> {
        let Some(mut at) = self.start() else {
            return Err(FieldError::new(
                "",
                "expected a path starting with a point [x, y], then points and arcs",
            ));
        };
        if self.0.len() < 2 {
            return Err(FieldError::new(
                "",
                "expected at least two steps: a start point and a point or an arc",
            ));
        }
        let mut out = Vec::with_capacity(self.0.len());
        for (k, step) in self.0.iter().enumerate().skip(1) {
            let here = k.to_string();
            at = match *step {
                PathStep::To(p) if p == at => {
                    return Err(FieldError::new(
                        here,
                        format!("[{}, {}] repeats the point before it", p.x, p.y),
                    ));
                }
                PathStep::To(p) => {
                    out.push(Primitive::segment(at, p));
                    p
                }
                PathStep::Arc { centre, angle } => {
                    let radius = (at - centre).length();
                    if radius.is_nan() || radius <= 0.0 || !angle.is_finite() || angle == 0.0 {
                        return Err(FieldError::new(
                            here,
                            format!(
                                "expected an arc around a centre other than the current point, turning by a non-zero angle; got centre [{}, {}], angle {angle}",
                                centre.x, centre.y
                            ),
                        ));
                    }
                    let from = at - centre;
                    out.push(Primitive::arc(centre, radius, from.y.atan2(from.x), angle));
                    rotate(at, centre, angle)
                }
            };
        }
        if closed && Some(at) != self.start() {
            out.push(Primitive::segment(at, self.start().unwrap_or(at)));
        }
        Ok(out)
    }

    /// Points along the path, for containment tests and drawing: its
    /// vertices, and its arcs as polylines of pieces no longer than `step`.
    pub fn points(&self, step: f64) -> Vec<DVec2> {
        let Some(mut at) = self.start() else {
            return Vec::new();
        };
        let mut out = vec![at];
        for s in &self.0[1..] {
            match *s {
                PathStep::To(p) => {
                    out.push(p);
                    at = p;
                }
                PathStep::Arc { centre, angle } => {
                    let from = at - centre;
                    let pts = super::circle_points(
                        centre,
                        from.length(),
                        from.y.atan2(from.x),
                        angle,
                        step,
                    );
                    out.extend(pts.into_iter().skip(1));
                    at = rotate(at, centre, angle);
                    if let Some(last) = out.last_mut() {
                        *last = at;
                    }
                }
            }
        }
        out
    }
}

/// `p` turned around `centre` by `angle`.
fn rotate(p: DVec2, centre: DVec2, angle: f64) -> DVec2 {
    let d = p - centre;
    let radius = d.length();
    let a = d.y.atan2(d.x) + angle;
    centre + radius * DVec2::new(a.cos(), a.sin())
}
