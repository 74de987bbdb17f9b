//! GSD frames in the HOOMD schema: what the `Trajectory` observer writes
//! with `format = "gsd"` and the `FromFile` placement reads. freud, OVITO,
//! MDAnalysis and the `gsd` Python package open them as they are.
//!
//! A frame holds the HOOMD chunks, in HOOMD's own precision:
//!
//! | chunk | type | what |
//! |---|---|---|
//! | `configuration/step` | u64 | the step of the measurement window |
//! | `configuration/dimensions` | u8 | 2 |
//! | `configuration/box` | f32 × 6 | `[Lx, Ly, 0, 0, 0, 0]`: the scene's area |
//! | `particles/N` | u32 | every disc, inside the system or waiting |
//! | `particles/types`, `particles/typeid` | | one type per diameter, `d1`, `d1.4`, … (one type `disc` beyond 256 diameters) |
//! | `particles/diameter` | f32 | |
//! | `particles/position`, `particles/velocity` | f32 × 3 | relative to the box centre (HOOMD's box is centred on the origin) |
//!
//! and discflow's values, exactly, as `log/` chunks (the `log` dict of a
//! `gsd.hoomd.Frame`):
//!
//! | chunk | type | what |
//! |---|---|---|
//! | `log/discflow/time` | f64 | model time: cycles (Monte Carlo) or time units (MD) |
//! | `log/discflow/box_centre` | f64 × 2 | the box centre in simulation coordinates |
//! | `log/particles/discflow/position`, `…/velocity` | f64 × 2 | in simulation coordinates |
//! | `log/particles/discflow/diameter` | f64 | |
//! | `log/particles/discflow/<column>` | i64 | each of the model's columns as viewed ([`crate::columns`]): the Monte Carlo model's `n_hit`, `n_no_hit` |
//! | `log/particles/discflow/<real column>` | f64 | each of the model's real columns: the frictional model's `omega`, `angle` |
//! | `log/particles/discflow/active` | u8 | 1 inside the system, 0 waiting outside |
//!
//! A model whose discs rotate (its real columns say so, [`crate::columns::Hoomd`])
//! also fills HOOMD's `particles/orientation` (f32 × 4, the quaternion of
//! the angle about `z`), `particles/moment_inertia` (f32 × 3, `(0, 0, m d²/8)`)
//! and `particles/angmom` (f32 × 4, HOOMD's quaternion momentum
//! `2 q ⊗ (0, 0, 0, I ω)`).
//!
//! A file from another program (no `discflow` chunks) is read from its
//! HOOMD chunks, in its own coordinates.

use std::path::Path;

use glam::DVec2;
use hoomd_gsd::file_layer::{GsdFile, Mode};
use serde::{Deserialize, Serialize};

use crate::columns::Hoomd;
use crate::particles::ParticleState;
use crate::world::World;
use crate::xyz::Disc;

/// The application name in the files' headers.
pub const APPLICATION: &str = concat!("discflow ", env!("CARGO_PKG_VERSION"));

/// Beyond this many distinct diameters every disc gets the one type `disc`
/// (a polydisperse system would otherwise have a type per disc).
pub const MAX_TYPES: usize = 256;

/// Where discflow's per-particle values are.
const PER_PARTICLE: &str = "log/particles/discflow/";

/// discflow's own per-particle chunks; any other chunk under
/// [`PER_PARTICLE`] is one of a model's columns (whole numbers or reals).
const OWN: [&str; 4] = ["position", "velocity", "diameter", "active"];

/// The first eight bytes of every GSD file.
const GSD_MAGIC: u64 = 0x65df_65df_65df_65df;

/// One frame, in discflow's precision (the HOOMD chunks are derived from it).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Frame {
    /// The step in the measurement window.
    pub step: u64,
    /// Model time.
    pub time: f64,
    /// The box's side lengths.
    pub size: [f64; 2],
    /// The box centre in simulation coordinates.
    pub centre: [f64; 2],
    /// Centres.
    pub position: Vec<[f64; 2]>,
    /// Velocities (zero in the Monte Carlo model).
    pub velocity: Vec<[f64; 2]>,
    /// Diameters.
    pub diameter: Vec<f64>,
    /// 1 for a disc inside the system, 0 for one waiting outside.
    pub active: Vec<u8>,
    /// The model's columns as viewed, in order (the Monte Carlo model's
    /// `n_hit`, `n_no_hit`): name and one value per disc.
    pub columns: Vec<(String, Vec<i64>)>,
    /// The model's real columns, in order: name and one value per disc.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub reals: Vec<(String, Vec<f64>)>,
    /// HOOMD's rotational chunks, for a model whose discs rotate.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rotation: Option<Box<Rotation>>,
}

/// HOOMD's rotational chunks of a frame, in HOOMD's precision.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Rotation {
    /// `particles/orientation`: `(cos θ/2, 0, 0, sin θ/2)`.
    pub orientation: Vec<[f32; 4]>,
    /// `particles/moment_inertia`: `(0, 0, I)`.
    pub moment_inertia: Vec<[f32; 3]>,
    /// `particles/angmom`: `2 q ⊗ (0, 0, 0, I ω)`.
    pub angmom: Vec<[f32; 4]>,
}

impl Rotation {
    /// The chunks of `world`'s discs, if its model gives them an angular
    /// velocity ([`Hoomd::AngularVelocity`]); a disc of mass `m` and
    /// diameter `d` is a uniform disc, `I = m d² / 8`.
    fn of(world: &World) -> Option<Box<Rotation>> {
        let p = world.particles();
        let real = |role: Hoomd| p.columns.reals().find(|r| r.1 == role).map(|r| r.2);
        let omega = real(Hoomd::AngularVelocity)?;
        let angle = real(Hoomd::Angle);
        let n = p.len();
        let inertia: Vec<f64> = (0..n)
            .map(|i| p.mass[i] * p.diameter[i] * p.diameter[i] / 8.0)
            .collect();
        let half = |i: usize| angle.map_or(0.0, |a| 0.5 * a[i]);
        Some(Box::new(Rotation {
            orientation: (0..n)
                .map(|i| [half(i).cos() as f32, 0.0, 0.0, half(i).sin() as f32])
                .collect(),
            moment_inertia: inertia.iter().map(|&m| [0.0, 0.0, m as f32]).collect(),
            angmom: (0..n)
                .map(|i| {
                    let l = 2.0 * inertia[i] * omega[i];
                    [
                        (-l * half(i).sin()) as f32,
                        0.0,
                        0.0,
                        (l * half(i).cos()) as f32,
                    ]
                })
                .collect(),
        }))
    }
}

impl Frame {
    /// The state of `world` at `step` (model time `time`).
    pub fn capture(world: &World, step: u64, time: f64) -> Frame {
        let p = world.particles();
        let a = world.scene().area();
        let (size, centre) = (a.max - a.min, 0.5 * (a.min + a.max));
        let xy = |v: &[DVec2]| v.iter().map(|x| [x.x, x.y]).collect();
        Frame {
            step,
            time,
            size: [size.x, size.y],
            centre: [centre.x, centre.y],
            position: xy(&p.position),
            velocity: xy(&p.velocity),
            diameter: p.diameter.clone(),
            active: p
                .state
                .iter()
                .map(|s| u8::from(*s == ParticleState::Active))
                .collect(),
            columns: p
                .columns
                .views()
                .map(|(name, v)| (name.to_string(), v.to_vec()))
                .collect(),
            reals: p
                .columns
                .reals()
                .map(|(name, _, v)| (name.to_string(), v.to_vec()))
                .collect(),
            rotation: Rotation::of(world),
        }
    }

    /// Its discs, as the `FromFile` placement takes them.
    pub fn discs(&self) -> Vec<Disc> {
        (0..self.position.len())
            .map(|i| Disc {
                position: DVec2::from(self.position[i]),
                velocity: DVec2::from(self.velocity[i]),
                diameter: self.diameter[i],
                active: self.active[i] != 0,
                values: self
                    .columns
                    .iter()
                    .map(|(name, v)| (name.clone(), v[i]))
                    .collect(),
                reals: self
                    .reals
                    .iter()
                    .map(|(name, v)| (name.clone(), v[i]))
                    .collect(),
            })
            .collect()
    }

    /// The type names and each disc's type id: one type per distinct
    /// diameter, smallest first.
    pub fn types(&self) -> (Vec<String>, Vec<u32>) {
        let mut distinct = self.diameter.clone();
        distinct.sort_by(f64::total_cmp);
        distinct.dedup();
        if distinct.len() > MAX_TYPES {
            return (vec!["disc".into()], vec![0; self.diameter.len()]);
        }
        let ids = self
            .diameter
            .iter()
            .map(|d| distinct.partition_point(|x| x < d) as u32)
            .collect();
        (distinct.iter().map(|d| format!("d{d}")).collect(), ids)
    }
}

/// A GSD file open for appending frames.
pub struct Writer {
    file: GsdFile,
}

impl std::fmt::Debug for Writer {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "gsd::Writer({} frames)", self.file.n_frames())
    }
}

impl Writer {
    /// Creates (or overwrites) the file at `path`.
    pub fn create(path: &Path) -> Result<Writer, String> {
        GsdFile::create(path, APPLICATION, "hoomd", (1, 4))
            .map(|file| Writer { file })
            .map_err(|e| describe(&e))
    }

    /// Appends one frame (buffered until [`Writer::sync`]).
    pub fn append(&mut self, frame: &Frame) -> Result<(), String> {
        self.write(frame)
            .map_err(|e| format!("writing a GSD frame: {}", describe(e.as_ref())))
    }

    fn write(&mut self, f: &Frame) -> Result<(), Box<dyn std::error::Error>> {
        let g = &mut self.file;
        let n = u32::try_from(f.position.len())?;
        let (cx, cy) = (f.centre[0], f.centre[1]);
        let (types, typeid) = f.types();
        g.write_scalars("configuration/step", [f.step])?;
        g.write_scalars("configuration/dimensions", [2u8])?;
        let [lx, ly] = f.size;
        g.write_scalars("configuration/box", [lx as f32, ly as f32, 0., 0., 0., 0.])?;
        g.write_scalars("particles/N", [n])?;
        g.write_arrays("particles/types", types.iter().map(|t| type_name(t)))?;
        g.write_scalars("particles/typeid", typeid)?;
        g.write_scalars("particles/diameter", f.diameter.iter().map(|&d| d as f32))?;
        let centred = f
            .position
            .iter()
            .map(|x| [(x[0] - cx) as f32, (x[1] - cy) as f32, 0.0]);
        g.write_arrays("particles/position", centred)?;
        let v32 = f.velocity.iter().map(|v| [v[0] as f32, v[1] as f32, 0.0]);
        g.write_arrays("particles/velocity", v32)?;
        if let Some(r) = &f.rotation {
            g.write_arrays("particles/orientation", r.orientation.iter().copied())?;
            g.write_arrays("particles/moment_inertia", r.moment_inertia.iter().copied())?;
            g.write_arrays("particles/angmom", r.angmom.iter().copied())?;
        }
        g.write_scalars("log/discflow/time", [f.time])?;
        g.write_scalars("log/discflow/box_centre", f.centre)?;
        g.write_arrays(
            "log/particles/discflow/position",
            f.position.iter().copied(),
        )?;
        g.write_arrays(
            "log/particles/discflow/velocity",
            f.velocity.iter().copied(),
        )?;
        g.write_scalars(
            "log/particles/discflow/diameter",
            f.diameter.iter().copied(),
        )?;
        for (name, values) in &f.columns {
            g.write_scalars(&format!("{PER_PARTICLE}{name}"), values.iter().copied())?;
        }
        for (name, values) in &f.reals {
            g.write_scalars(&format!("{PER_PARTICLE}{name}"), values.iter().copied())?;
        }
        g.write_scalars("log/particles/discflow/active", f.active.iter().copied())?;
        g.end_frame()?;
        Ok(())
    }

    /// Writes every frame appended so far to the file.
    pub fn sync(&mut self) -> Result<(), String> {
        self.file
            .sync_all()
            .map_err(|e| format!("writing the GSD file: {}", describe(&e)))
    }

    /// Frames appended (written or buffered).
    pub fn frames(&self) -> u64 {
        self.file.n_frames()
    }
}

/// A type name as the HOOMD schema stores it: NUL-padded bytes.
fn type_name(t: &str) -> [u8; 64] {
    let mut out = [0u8; 64];
    for (o, b) in out.iter_mut().zip(t.bytes().take(63)) {
        *o = b;
    }
    out
}

/// A GSD file open for reading.
pub struct Reader {
    file: GsdFile,
}

impl Reader {
    /// Opens the file at `path`.
    pub fn open(path: &Path) -> Result<Reader, String> {
        use std::io::Read;
        let mut magic = [0u8; 8];
        std::fs::File::open(path)
            .and_then(|mut f| f.read(&mut magic))
            .map_err(|e| format!("cannot read {}: {e}", path.display()))?;
        if u64::from_le_bytes(magic) != GSD_MAGIC {
            return Err(format!(
                "{}: not a GSD file (it does not start with GSD's identifier)",
                path.display()
            ));
        }
        GsdFile::open(path, Mode::Read)
            .map(|file| Reader { file })
            .map_err(|e| describe(&e))
    }

    /// Its complete frames.
    pub fn frames(&self) -> u64 {
        self.file.n_frames()
    }

    /// Frame `k` (0 the first). Chunks a frame lacks take frame 0's value,
    /// as the HOOMD schema says, and then the schema's default.
    pub fn frame(&self, k: u64) -> Result<Frame, String> {
        let k = crate::xyz::pick_frame(i64::try_from(k).unwrap_or(i64::MAX), self.frames())?;
        self.read(k).map_err(|e| format!("frame {k}: {e}"))
    }

    /// Frame `index` counted as in Python: 0 the first, -1 the last; with the
    /// number of frames.
    pub fn frame_at(&self, index: i64) -> Result<(Frame, u64), String> {
        let k = crate::xyz::pick_frame(index, self.frames())?;
        Ok((self.frame(k)?, self.frames()))
    }

    /// The frame that holds chunk `name`: `k`, else frame 0.
    fn holder(&self, k: u64, name: &str) -> Option<u64> {
        [k, 0]
            .into_iter()
            .find(|&f| self.file.find_chunk(f, name).is_some())
    }

    fn scalars<T: hoomd_gsd::file_layer::Type>(
        &self,
        k: u64,
        name: &str,
    ) -> Result<Option<Vec<T>>, String> {
        let Some(f) = self.holder(k, name) else {
            return Ok(None);
        };
        let it = self
            .file
            .iter_scalars::<T>(f, name)
            .map_err(|e| describe(&e))?;
        Ok(Some(it.collect()))
    }

    fn arrays<T: hoomd_gsd::file_layer::Type, const M: usize>(
        &self,
        k: u64,
        name: &str,
    ) -> Result<Option<Vec<[T; M]>>, String> {
        let Some(f) = self.holder(k, name) else {
            return Ok(None);
        };
        let it = self
            .file
            .iter_arrays::<T, M>(f, name)
            .map_err(|e| describe(&e))?;
        Ok(Some(it.collect()))
    }

    fn read(&self, k: u64) -> Result<Frame, String> {
        let n = match self.scalars::<u32>(k, "particles/N")?.as_deref() {
            Some([n]) => *n as usize,
            Some(_) => return Err("particles/N: expected one value".into()),
            None => 0,
        };
        let sized = |name: &str, len: usize| -> Result<(), String> {
            if len == n {
                Ok(())
            } else {
                Err(format!("{name} holds {len} values, particles/N is {n}"))
            }
        };
        let step = self
            .scalars::<u64>(k, "configuration/step")?
            .and_then(|s| s.first().copied())
            .unwrap_or(0);
        let boxed = self
            .scalars::<f32>(k, "configuration/box")?
            .unwrap_or_else(|| vec![1.0; 3]);
        let size = [
            f64::from(boxed.first().copied().unwrap_or(1.0)),
            f64::from(boxed.get(1).copied().unwrap_or(1.0)),
        ];
        let time = self
            .scalars::<f64>(k, "log/discflow/time")?
            .and_then(|t| t.first().copied())
            .unwrap_or(step as f64);
        let centre = match self.scalars::<f64>(k, "log/discflow/box_centre")? {
            Some(c) if c.len() == 2 => [c[0], c[1]],
            Some(_) => return Err("log/discflow/box_centre: expected two values".into()),
            None => [0.0, 0.0],
        };
        let position = match self.arrays::<f64, 2>(k, "log/particles/discflow/position")? {
            Some(x) => x,
            None => self
                .arrays::<f32, 3>(k, "particles/position")?
                .unwrap_or_else(|| vec![[0.0; 3]; n])
                .iter()
                .map(|x| [f64::from(x[0]) + centre[0], f64::from(x[1]) + centre[1]])
                .collect(),
        };
        sized("the positions", position.len())?;
        let velocity = match self.arrays::<f64, 2>(k, "log/particles/discflow/velocity")? {
            Some(v) => v,
            None => self
                .arrays::<f32, 3>(k, "particles/velocity")?
                .unwrap_or_else(|| vec![[0.0; 3]; n])
                .iter()
                .map(|v| [f64::from(v[0]), f64::from(v[1])])
                .collect(),
        };
        sized("the velocities", velocity.len())?;
        let diameter = match self.scalars::<f64>(k, "log/particles/discflow/diameter")? {
            Some(d) => d,
            None => self
                .scalars::<f32>(k, "particles/diameter")?
                .unwrap_or_else(|| vec![1.0; n])
                .into_iter()
                .map(f64::from)
                .collect(),
        };
        sized("the diameters", diameter.len())?;
        if let Some(d) = diameter.iter().find(|d| !(d.is_finite() && **d > 0.0)) {
            return Err(format!("expected positive diameters, found {d}"));
        }
        let active = self
            .scalars::<u8>(k, "log/particles/discflow/active")?
            .unwrap_or_else(|| vec![1; n]);
        sized("log/particles/discflow/active", active.len())?;
        // in the order they were first written: the model's order
        let mut names: Vec<(u16, &str)> = self
            .file
            .name_id()
            .iter()
            .filter_map(|(name, &id)| Some((id, name.strip_prefix(PER_PARTICLE)?)))
            .filter(|(_, name)| !OWN.contains(name))
            .collect();
        names.sort_unstable();
        let (mut columns, mut reals) = (Vec::with_capacity(names.len()), Vec::new());
        for (_, name) in names {
            let chunk = format!("{PER_PARTICLE}{name}");
            let kind = self
                .holder(k, &chunk)
                .and_then(|f| self.file.find_chunk(f, &chunk))
                .and_then(|e| e.data_type());
            use hoomd_gsd::file_layer::DataType;
            if kind == Some(DataType::I64) {
                if let Some(values) = self.scalars::<i64>(k, &chunk)? {
                    sized(&chunk, values.len())?;
                    columns.push((name.to_string(), values));
                }
            } else if kind == Some(DataType::F64)
                && let Some(values) = self.scalars::<f64>(k, &chunk)?
            {
                sized(&chunk, values.len())?;
                if values.iter().any(|x| !x.is_finite()) {
                    return Err(format!("{chunk}: expected finite values"));
                }
                reals.push((name.to_string(), values));
            }
        }
        let rotation = match (
            self.arrays::<f32, 4>(k, "particles/orientation")?,
            self.arrays::<f32, 3>(k, "particles/moment_inertia")?,
            self.arrays::<f32, 4>(k, "particles/angmom")?,
        ) {
            (Some(orientation), Some(moment_inertia), Some(angmom)) => {
                sized("particles/orientation", orientation.len())?;
                sized("particles/moment_inertia", moment_inertia.len())?;
                sized("particles/angmom", angmom.len())?;
                Some(Box::new(Rotation {
                    orientation,
                    moment_inertia,
                    angmom,
                }))
            }
            _ => None,
        };
        let finite = |v: &[[f64; 2]]| v.iter().flatten().all(|x| x.is_finite());
        if !finite(&position) || !finite(&velocity) {
            return Err("expected finite positions and velocities".into());
        }
        Ok(Frame {
            step,
            time,
            size,
            centre,
            position,
            velocity,
            diameter,
            active,
            columns,
            reals,
            rotation,
        })
    }
}

/// An error with its causes (hoomd-gsd's messages name the file).
fn describe(e: &dyn std::error::Error) -> String {
    let mut s = e.to_string();
    let mut source = e.source();
    while let Some(cause) = source {
        s.push_str(&format!(": {cause}"));
        source = cause.source();
    }
    s
}
