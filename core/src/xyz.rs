//! Extended XYZ frames: what the `Trajectory` observer writes and the
//! `FromFile` placement reads. OVITO and ASE open them as they are.
//!
//! ```text
//! 3
//! Properties=species:S:1:pos:R:3:velo:R:3:radius:R:1:diameter:R:1:n_hit:I:1:n_no_hit:I:1:active:I:1 Step=1000 Time=1000 Origin="-41.5 0 0" Lattice="83 0 0 0 83 0 0 0 1" pbc="F F F"
//! D 0.25 3.5 0 0 0 0 0.5 1 -2 0 1
//! ...
//! ```
//!
//! Between `diameter` and `active` come the model's columns
//! ([`crate::columns`]): the Monte Carlo model's `n_hit` and `n_no_hit`
//! above; a model without columns has none. Numbers are written in Rust's
//! shortest round-trip form, so a frame read back gives exactly the
//! positions that were written.

use std::fmt::Write;

use glam::DVec2;

use crate::particles::ParticleState;
use crate::world::World;

/// The properties every frame has, before the model's columns.
pub const PROPERTIES: &str = "species:S:1:pos:R:3:velo:R:3:radius:R:1:diameter:R:1";

/// The `Properties=` of a frame of `world`: [`PROPERTIES`], then the
/// model's columns as they are viewed ([`crate::columns::Columns::views`];
/// the Monte Carlo model's `n_hit`, `n_no_hit`), then `active`.
pub fn properties(world: &World) -> String {
    let mut s = PROPERTIES.to_string();
    for (name, _) in world.particles().columns.views() {
        let _ = write!(s, ":{name}:I:1");
    }
    for (name, _, _) in world.particles().columns.reals() {
        let _ = write!(s, ":{name}:R:1");
    }
    s.push_str(":active:I:1");
    s
}

/// Appends one frame of `world` to `out`.
pub fn write_frame(out: &mut String, world: &World, step: u64, time: f64) {
    let p = world.particles();
    let views: Vec<_> = p.columns.views().map(|(_, v)| v).collect();
    let reals: Vec<_> = p.columns.reals().map(|(_, _, v)| v).collect();
    let a = world.scene().area();
    let size = a.max - a.min;
    let pbc = if world.scene().periodic().is_some() {
        "T T F"
    } else {
        "F F F"
    };
    let _ = writeln!(out, "{}", p.len());
    let _ = writeln!(
        out,
        "Properties={} Step={step} Time={time} Origin=\"{} {} 0\" Lattice=\"{} 0 0 0 {} 0 0 0 1\" pbc=\"{pbc}\"",
        properties(world),
        a.min.x,
        a.min.y,
        size.x,
        size.y
    );
    for i in 0..p.len() {
        let (x, v) = (p.position[i], p.velocity[i]);
        let _ = write!(
            out,
            "D {} {} 0 {} {} 0 {} {}",
            x.x, x.y, v.x, v.y, p.radius[i], p.diameter[i],
        );
        for view in &views {
            let _ = write!(out, " {}", view.get(i));
        }
        for values in &reals {
            let _ = write!(out, " {}", values[i]);
        }
        let _ = writeln!(out, " {}", u8::from(p.state[i] == ParticleState::Active));
    }
}

/// One particle of a frame read back.
#[derive(Debug, Clone, PartialEq)]
pub struct Disc {
    /// Centre.
    pub position: DVec2,
    /// Velocity (zero when the file has none).
    pub velocity: DVec2,
    /// Diameter, from `diameter` or twice `radius`.
    pub diameter: f64,
    /// Whether it is inside the system (`active`, default 1).
    pub active: bool,
    /// The file's other whole-number properties, by name: what a model's
    /// columns are read back from (`n_hit`, `n_no_hit`).
    pub values: Vec<(String, i64)>,
    /// The file's other real properties of one value, by name: what a
    /// model's real columns are read back from (`omega`, `angle`).
    pub reals: Vec<(String, f64)>,
}

impl Disc {
    /// The value of the whole-number property `name`, if the file has it.
    pub fn value(&self, name: &str) -> Option<i64> {
        self.values.iter().find(|(n, _)| n == name).map(|(_, v)| *v)
    }

    /// The value of the real property `name`, if the file has it.
    pub fn real(&self, name: &str) -> Option<f64> {
        self.reals.iter().find(|(n, _)| n == name).map(|(_, v)| *v)
    }
}

/// One frame read back.
#[derive(Debug, Clone, PartialEq)]
pub struct Frame {
    /// The line the frame starts on (1-based).
    pub line: usize,
    /// Its particles.
    pub discs: Vec<Disc>,
}

/// Where each needed property sits in a particle line.
#[derive(Debug, Default)]
struct Columns {
    pos: Option<usize>,
    velo: Option<usize>,
    radius: Option<usize>,
    diameter: Option<usize>,
    active: Option<usize>,
    /// Other whole-number properties of one value: name and place.
    ints: Vec<(String, usize)>,
    /// Other real properties of one value: name and place.
    reals: Vec<(String, usize)>,
    width: usize,
}

fn columns(comment: &str, line: usize) -> Result<Columns, String> {
    let spec = comment
        .split_whitespace()
        .find_map(|t| t.strip_prefix("Properties="))
        .ok_or_else(|| format!("line {line}: no Properties= on the frame's comment line"))?;
    let parts: Vec<&str> = spec.split(':').collect();
    if !parts.len().is_multiple_of(3) {
        return Err(format!(
            "line {line}: Properties={spec}: expected name:type:count triples"
        ));
    }
    let mut c = Columns::default();
    let mut at = 0usize;
    for t in parts.chunks(3) {
        let count: usize = t[2]
            .parse()
            .map_err(|_| format!("line {line}: Properties: `{}` is not a count", t[2]))?;
        let slot = match t[0].to_ascii_lowercase().as_str() {
            "pos" => Some(&mut c.pos),
            "velo" | "vel" | "velocities" => Some(&mut c.velo),
            "radius" => Some(&mut c.radius),
            "diameter" => Some(&mut c.diameter),
            "active" => Some(&mut c.active),
            _ => None,
        };
        match slot {
            Some(s) => *s = Some(at),
            None if t[1].eq_ignore_ascii_case("I") && count == 1 => {
                c.ints.push((t[0].to_string(), at))
            }
            None if t[1].eq_ignore_ascii_case("R") && count == 1 => {
                c.reals.push((t[0].to_string(), at))
            }
            None => {}
        }
        at += count;
    }
    if c.pos.is_none() {
        return Err(format!("line {line}: Properties has no pos column"));
    }
    if c.radius.is_none() && c.diameter.is_none() {
        return Err(format!(
            "line {line}: Properties has neither a radius nor a diameter column"
        ));
    }
    c.width = at;
    Ok(c)
}

fn disc(fields: &[&str], c: &Columns, line: usize) -> Result<Disc, String> {
    if fields.len() < c.width {
        return Err(format!(
            "line {line}: expected {} columns, found {}",
            c.width,
            fields.len()
        ));
    }
    let num = |k: usize| -> Result<f64, String> {
        let v: f64 = fields[k]
            .parse()
            .map_err(|_| format!("line {line}: `{}` is not a number", fields[k]))?;
        if v.is_finite() {
            Ok(v)
        } else {
            Err(format!(
                "line {line}: `{}` is not a finite number",
                fields[k]
            ))
        }
    };
    let int = |k: usize| -> Result<i64, String> {
        fields[k]
            .parse()
            .map_err(|_| format!("line {line}: `{}` is not a whole number", fields[k]))
    };
    let pos = c.pos.unwrap_or(0);
    let position = DVec2::new(num(pos)?, num(pos + 1)?);
    let velocity = match c.velo {
        Some(k) => DVec2::new(num(k)?, num(k + 1)?),
        None => DVec2::ZERO,
    };
    let diameter = match (c.diameter, c.radius) {
        (Some(k), _) => num(k)?,
        (None, Some(k)) => 2.0 * num(k)?,
        (None, None) => 0.0,
    };
    if diameter <= 0.0 {
        return Err(format!(
            "line {line}: expected a positive diameter, got {diameter}"
        ));
    }
    let values = c
        .ints
        .iter()
        .map(|(name, k)| Ok((name.clone(), int(*k)?)))
        .collect::<Result<Vec<_>, String>>()?;
    let reals = c
        .reals
        .iter()
        .map(|(name, k)| Ok((name.clone(), num(*k)?)))
        .collect::<Result<Vec<_>, String>>()?;
    let active = match c.active {
        Some(k) => match fields[k] {
            "1" | "T" | "true" => true,
            "0" | "F" | "false" => false,
            other => return Err(format!("line {line}: active is `{other}`, expected 1 or 0")),
        },
        None => true,
    };
    Ok(Disc {
        position,
        velocity,
        diameter,
        active,
        values,
        reals,
    })
}

/// Reads frame `index` of an extended-XYZ text (negative: from the end,
/// -1 being the last), and how many frames the text has. Errors name the
/// line.
pub fn read_frame(text: &str, index: i64) -> Result<(Frame, usize), String> {
    let mut frames: Vec<(usize, usize)> = Vec::new(); // (line number, index into `all`)
    let all: Vec<&str> = text.lines().collect();
    // first pass: where each frame starts (counts only), so that a big file
    // is parsed fully for one frame only
    let mut k = 0usize;
    while k < all.len() {
        let head = all[k].trim();
        if head.is_empty() {
            k += 1;
            continue;
        }
        let n: usize = head.parse().map_err(|_| {
            format!(
                "line {}: expected the number of particles of a frame, found `{head}`",
                k + 1
            )
        })?;
        if k + 1 + n >= all.len() {
            return Err(format!(
                "line {}: the frame announces {n} particles (and a comment line) but only {} lines follow",
                k + 1,
                all.len() - k - 1
            ));
        }
        frames.push((k + 1, k));
        k += 2 + n;
    }
    let count = frames.len();
    let pick = pick_frame(index, count as u64)?;
    let (line, start) = frames[pick as usize];
    let n: usize = all[start].trim().parse().unwrap_or(0);
    let c = columns(all[start + 1], line + 1)?;
    let mut discs = Vec::with_capacity(n);
    for j in 0..n {
        let l = start + 2 + j;
        let fields: Vec<&str> = all[l].split_whitespace().collect();
        discs.push(disc(&fields, &c, l + 1)?);
    }
    Ok((Frame { line, discs }, count))
}

/// Which of `count` frames `index` names, counted as in Python: 0 the
/// first, -1 the last.
pub fn pick_frame(index: i64, count: u64) -> Result<u64, String> {
    if count == 0 {
        return Err("the file holds no frame".to_string());
    }
    let last = i64::try_from(count - 1).unwrap_or(i64::MAX);
    let pick = if index < 0 { last + 1 + index } else { index };
    if pick < 0 || pick > last {
        return Err(format!(
            "frame {index} does not exist: the file holds {count} frame{} (0 to {last}, or -1 for the last)",
            if count == 1 { "" } else { "s" },
        ));
    }
    Ok(pick as u64)
}
