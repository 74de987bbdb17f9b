//! Per-particle state that a model owns: columns it declares, that the
//! particle store keeps beside what every family shares.
//!
//! The store itself holds what every model family needs (position, size,
//! velocity, mass, active or waiting). What only one model needs — the
//! Tetris counters of the Monte Carlo model, a frictional model's angular
//! velocities — is a *column*: the model declares it
//! ([`crate::Model::columns`]), the store creates it zeroed beside the
//! particles, checkpoints keep it, trajectories write it, and observers read
//! it by name ([`Columns::view`]), with an error that names what the model
//! does keep when it is not there.
//!
//! A column holds whole numbers ([`ColumnKind::Integer`]: counters, flags)
//! or reals ([`ColumnKind::Real`]: a frictional model's angular velocity
//! and angle). A real column may say what it is in HOOMD's schema
//! ([`Hoomd`]), so that GSD files carry it where OVITO and freud look.
//!
//! An integer column may be seen through *views*: the Monte Carlo model keeps its two
//! counters in one number (one of them is always zero) and shows them as
//! `n_hit` and `n_no_hit`. Files and observers see the views; the model
//! works on the column.
//!
//! ```
//! use discflow_core::columns::{ColumnSpec, Columns, View};
//!
//! /// Net hops of each particle, seen as hops up and hops down.
//! const HOPS: ColumnSpec = ColumnSpec {
//!     name: "hops",
//!     summary: "net hops up minus hops down",
//!     kind: discflow_core::columns::ColumnKind::Integer,
//!     views: &[
//!         View { name: "up", summary: "net hops up", read: |v| v.max(0), restore: |c, v| c + v },
//!         View { name: "down", summary: "net hops down", read: |v| v.min(0), restore: |c, v| c + v },
//!     ],
//! };
//!
//! let mut columns = Columns::new(&[HOPS], 3);
//! columns.int_mut("hops").unwrap()[1] = -2;
//! assert_eq!(columns.view("down").unwrap().get(1), -2);
//! assert_eq!(columns.view("up").unwrap().get(1), 0);
//! let missing = columns.view("omega").unwrap_err().to_string();
//! assert_eq!(missing, "the model keeps no per-particle `omega`; it keeps: up, down (column hops)");
//! ```

use std::collections::BTreeMap;

/// A column a model declares ([`crate::Model::columns`]).
#[derive(Debug, Clone, Copy)]
pub struct ColumnSpec {
    /// Its name (`"streak"`): what checkpoints store it under.
    pub name: &'static str,
    /// What it holds, for `discflow plugins` and the documentation.
    pub summary: &'static str,
    /// Whole numbers or reals.
    pub kind: ColumnKind,
    /// How files and observers see an integer column; empty: as itself,
    /// under its name. A real column has none.
    pub views: &'static [View],
}

/// What a column holds.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ColumnKind {
    /// Whole numbers (`i64`).
    Integer,
    /// Reals (`f64`), with what they are in HOOMD's schema.
    Real(Hoomd),
}

/// What a real column is in HOOMD's GSD schema, so that the trajectory
/// writer also fills the chunk that other tools read.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Hoomd {
    /// Nothing HOOMD names: only discflow's own chunk.
    None,
    /// The angular velocity `ω` about `z` of a uniform disc: the writer
    /// adds `particles/moment_inertia` `(0, 0, I)` with `I = m d² / 8` and
    /// `particles/angmom` `(0, 0, 0, 2 I ω)` (HOOMD's quaternion momentum
    /// of a body at its reference orientation).
    AngularVelocity,
    /// The angle `θ` about `z`, radians: `particles/orientation`
    /// `(cos θ/2, 0, 0, sin θ/2)`. Written before the angular momentum,
    /// which then uses it: `(−2 I ω sin θ/2, 0, 0, 2 I ω cos θ/2)`.
    Angle,
}

/// One way of reading an integer column: what files and observers see.
#[derive(Debug, Clone, Copy)]
pub struct View {
    /// The name files and observers use (`"n_hit"`).
    pub name: &'static str,
    /// What it means.
    pub summary: &'static str,
    /// Its value from the column's.
    pub read: fn(i64) -> i64,
    /// The column's value with this view's value put back into it,
    /// starting from 0 and going over the views in order (a file read back).
    pub restore: fn(i64, i64) -> i64,
}

/// A model's columns, for `N` particles.
#[derive(Debug, Clone, Default)]
pub struct Columns {
    specs: Vec<ColumnSpec>,
    /// An integer column's values (empty for a real column).
    data: Vec<Vec<i64>>,
    /// A real column's values (empty for an integer column).
    reals: Vec<Vec<f64>>,
}

/// A column or view that the model does not keep.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct MissingColumn {
    /// What was asked for.
    pub name: String,
    /// What the model keeps, as a list for the message.
    pub kept: String,
}

impl std::fmt::Display for MissingColumn {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        if self.kept.is_empty() {
            write!(
                f,
                "the model keeps no per-particle `{}` (it keeps no per-particle columns)",
                self.name
            )
        } else {
            write!(
                f,
                "the model keeps no per-particle `{}`; it keeps: {}",
                self.name, self.kept
            )
        }
    }
}

impl std::error::Error for MissingColumn {}

/// Whether columns declared as `specs` give a column or view called
/// `name` (an observer's check at load time).
pub fn declared(specs: &[ColumnSpec], name: &str) -> Result<(), MissingColumn> {
    Columns::new(specs, 0).view(name).map(|_| ())
}

/// A view of a column, ready to read.
#[derive(Debug, Clone, Copy)]
pub struct IntView<'a> {
    values: &'a [i64],
    read: Option<fn(i64) -> i64>,
}

impl IntView<'_> {
    /// The value for particle `i`.
    #[inline(always)]
    pub fn get(&self, i: usize) -> i64 {
        let v = self.values[i];
        match self.read {
            Some(f) => f(v),
            None => v,
        }
    }

    /// Every particle's value.
    pub fn to_vec(&self) -> Vec<i64> {
        (0..self.values.len()).map(|i| self.get(i)).collect()
    }
}

impl Columns {
    /// Zeroed columns of `specs` for `n` particles.
    pub fn new(specs: &[ColumnSpec], n: usize) -> Self {
        let len = |real: bool| {
            move |s: &ColumnSpec| {
                if matches!(s.kind, ColumnKind::Real(_)) == real {
                    n
                } else {
                    0
                }
            }
        };
        Self {
            specs: specs.to_vec(),
            data: specs.iter().map(len(false)).map(|n| vec![0; n]).collect(),
            reals: specs.iter().map(len(true)).map(|n| vec![0.0; n]).collect(),
        }
    }

    /// Whether the model keeps no columns.
    pub fn is_empty(&self) -> bool {
        self.specs.is_empty()
    }

    /// The declared columns.
    pub fn specs(&self) -> &[ColumnSpec] {
        &self.specs
    }

    fn index(&self, name: &str) -> Result<usize, MissingColumn> {
        self.specs
            .iter()
            .position(|s| s.name == name)
            .ok_or_else(|| self.missing(name))
    }

    fn real_index(&self, name: &str) -> Result<usize, MissingColumn> {
        self.specs
            .iter()
            .position(|s| s.name == name && matches!(s.kind, ColumnKind::Real(_)))
            .ok_or_else(|| self.missing(name))
    }

    fn missing(&self, name: &str) -> MissingColumn {
        let kept: Vec<String> = self
            .specs
            .iter()
            .map(|s| {
                if s.views.is_empty() {
                    s.name.to_string()
                } else {
                    let views: Vec<&str> = s.views.iter().map(|v| v.name).collect();
                    format!("{} (column {})", views.join(", "), s.name)
                }
            })
            .collect();
        MissingColumn {
            name: name.to_string(),
            kept: kept.join("; "),
        }
    }

    /// The integer column `name`.
    pub fn int(&self, name: &str) -> Result<&[i64], MissingColumn> {
        self.index(name).map(|k| self.data[k].as_slice())
    }

    /// The integer column `name`, to change.
    pub fn int_mut(&mut self, name: &str) -> Result<&mut [i64], MissingColumn> {
        let k = self.index(name)?;
        Ok(self.data[k].as_mut_slice())
    }

    /// Takes the column `name` out (an empty one stays in its place), so
    /// that a dynamics can change it while it changes the rest of the
    /// world; put it back with [`Columns::put_int`] before the step ends.
    pub fn take_int(&mut self, name: &str) -> Result<Vec<i64>, MissingColumn> {
        let k = self.index(name)?;
        Ok(std::mem::take(&mut self.data[k]))
    }

    /// Puts back what [`Columns::take_int`] took.
    pub fn put_int(&mut self, name: &str, values: Vec<i64>) {
        if let Ok(k) = self.index(name) {
            self.data[k] = values;
        }
    }

    /// The real column `name`.
    pub fn real(&self, name: &str) -> Result<&[f64], MissingColumn> {
        self.real_index(name).map(|k| self.reals[k].as_slice())
    }

    /// The real column `name`, to change.
    pub fn real_mut(&mut self, name: &str) -> Result<&mut [f64], MissingColumn> {
        let k = self.real_index(name)?;
        Ok(self.reals[k].as_mut_slice())
    }

    /// Takes the real column `name` out (an empty one stays in its place),
    /// so that a dynamics can change it beside another column; put it back
    /// with [`Columns::put_real`] before the step ends.
    pub fn take_real(&mut self, name: &str) -> Result<Vec<f64>, MissingColumn> {
        let k = self.real_index(name)?;
        Ok(std::mem::take(&mut self.reals[k]))
    }

    /// Puts back what [`Columns::take_real`] took.
    pub fn put_real(&mut self, name: &str, values: Vec<f64>) {
        if let Ok(k) = self.real_index(name) {
            self.reals[k] = values;
        }
    }

    /// Every real column with what it is in HOOMD's schema, in declaration
    /// order: what trajectories write.
    pub fn reals(&self) -> impl Iterator<Item = (&'static str, Hoomd, &[f64])> + '_ {
        self.specs
            .iter()
            .zip(&self.reals)
            .filter_map(|(spec, values)| match spec.kind {
                ColumnKind::Real(h) => Some((spec.name, h, values.as_slice())),
                ColumnKind::Integer => None,
            })
    }

    /// The column or view called `name`, as observers and files see it.
    pub fn view(&self, name: &str) -> Result<IntView<'_>, MissingColumn> {
        self.views()
            .find(|(n, _)| *n == name)
            .map(|(_, v)| v)
            .ok_or_else(|| self.missing(name))
    }

    /// Every view, in declaration order: what trajectories write.
    pub fn views(&self) -> impl Iterator<Item = (&'static str, IntView<'_>)> + '_ {
        self.specs
            .iter()
            .zip(&self.data)
            .filter(|(spec, _)| spec.kind == ColumnKind::Integer)
            .flat_map(|(spec, values)| {
                let own = spec
                    .views
                    .is_empty()
                    .then_some((spec.name, IntView { values, read: None }));
                own.into_iter().chain(spec.views.iter().map(move |v| {
                    (
                        v.name,
                        IntView {
                            values,
                            read: Some(v.read),
                        },
                    )
                }))
            })
    }

    /// Sets particle `i`'s columns from named values (a file read back):
    /// each column from its views, in order; a view missing from `named`
    /// counts as 0; names this model does not keep are ignored. The error
    /// names the views whose values no column value gives (`n_hit = -3`
    /// with `n_no_hit = 2`: one of them is always 0).
    pub fn restore_from(
        &mut self,
        i: usize,
        named: &dyn Fn(&str) -> Option<i64>,
    ) -> Result<(), String> {
        for (spec, values) in self.specs.iter().zip(&mut self.data) {
            if spec.kind != ColumnKind::Integer {
                continue;
            }
            if spec.views.is_empty() {
                values[i] = named(spec.name).unwrap_or(0);
                continue;
            }
            let given: Vec<i64> = spec
                .views
                .iter()
                .map(|v| named(v.name).unwrap_or(0))
                .collect();
            let c = spec
                .views
                .iter()
                .zip(&given)
                .fold(0, |c, (v, &x)| (v.restore)(c, x));
            if spec
                .views
                .iter()
                .zip(&given)
                .any(|(v, &x)| (v.read)(c) != x)
            {
                let said: Vec<String> = spec
                    .views
                    .iter()
                    .zip(&given)
                    .map(|(v, x)| format!("{} = {x}", v.name))
                    .collect();
                let meaning: Vec<String> = spec
                    .views
                    .iter()
                    .map(|v| format!("{}: {}", v.name, v.summary))
                    .collect();
                return Err(format!(
                    "{} cannot hold together ({})",
                    said.join(", "),
                    meaning.join("; ")
                ));
            }
            values[i] = c;
        }
        Ok(())
    }

    /// Sets particle `i`'s real columns from named values (a file read
    /// back); a column missing from `named` counts as 0.
    pub fn restore_reals_from(&mut self, i: usize, named: &dyn Fn(&str) -> Option<f64>) {
        for (spec, values) in self.specs.iter().zip(&mut self.reals) {
            if let ColumnKind::Real(_) = spec.kind {
                values[i] = named(spec.name).unwrap_or(0.0);
            }
        }
    }

    /// Bytes of the columns' data.
    pub fn heap_bytes(&self) -> usize {
        self.data.iter().map(|v| v.capacity() * 8).sum::<usize>()
            + self.reals.iter().map(|v| v.capacity() * 8).sum::<usize>()
    }

    /// The integer columns by name, for a checkpoint.
    pub fn snapshot(&self) -> BTreeMap<String, Vec<i64>> {
        self.of_kind(false)
            .map(|k| (self.specs[k].name.to_string(), self.data[k].clone()))
            .collect()
    }

    /// The real columns by name, for a checkpoint.
    pub fn snapshot_reals(&self) -> BTreeMap<String, Vec<f64>> {
        self.of_kind(true)
            .map(|k| (self.specs[k].name.to_string(), self.reals[k].clone()))
            .collect()
    }

    /// The indices of the integer (`real` false) or real columns.
    fn of_kind(&self, real: bool) -> impl Iterator<Item = usize> + '_ {
        (0..self.specs.len())
            .filter(move |&k| matches!(self.specs[k].kind, ColumnKind::Real(_)) == real)
    }

    /// Puts back what [`Columns::snapshot`] and [`Columns::snapshot_reals`]
    /// saved; the error says what does not fit.
    pub fn restore(
        &mut self,
        saved: &BTreeMap<String, Vec<i64>>,
        saved_reals: &BTreeMap<String, Vec<f64>>,
        n: usize,
    ) -> Result<(), String> {
        let names = |real: bool| -> Vec<&'static str> {
            self.of_kind(real).map(|k| self.specs[k].name).collect()
        };
        if saved.len() + saved_reals.len() != self.specs.len() {
            let held: Vec<&String> = saved.keys().chain(saved_reals.keys()).collect();
            let kept: Vec<&str> = names(false).into_iter().chain(names(true)).collect();
            return Err(format!(
                "it holds the columns {held:?}, the model keeps {kept:?}"
            ));
        }
        fn put<T: Clone>(
            name: &str,
            saved: &BTreeMap<String, Vec<T>>,
            data: &mut Vec<T>,
            n: usize,
        ) -> Result<(), String> {
            match saved.get(name) {
                Some(v) if v.len() == n => {
                    data.clone_from(v);
                    Ok(())
                }
                Some(v) => Err(format!(
                    "its column `{name}` holds {} values, the scenario has {n} particles",
                    v.len()
                )),
                None => Err(format!("it lacks the model's column `{name}`")),
            }
        }
        for k in 0..self.specs.len() {
            let name = self.specs[k].name;
            match self.specs[k].kind {
                ColumnKind::Integer => put(name, saved, &mut self.data[k], n)?,
                ColumnKind::Real(_) => put(name, saved_reals, &mut self.reals[k], n)?,
            }
        }
        Ok(())
    }

    /// Whether every column has `n` values.
    pub fn all_of_len(&self, n: usize) -> bool {
        self.of_kind(false).all(|k| self.data[k].len() == n)
            && self.of_kind(true).all(|k| self.reals[k].len() == n)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const STREAK: ColumnSpec = ColumnSpec {
        name: "streak",
        summary: "",
        kind: ColumnKind::Integer,
        views: &[
            View {
                name: "n_hit",
                summary: "",
                read: |s| s.min(0),
                restore: |c, v| c + v,
            },
            View {
                name: "n_no_hit",
                summary: "",
                read: |s| s.max(0),
                restore: |c, v| c + v,
            },
        ],
    };
    const PLAIN: ColumnSpec = ColumnSpec {
        name: "flag",
        summary: "",
        kind: ColumnKind::Integer,
        views: &[],
    };

    #[test]
    fn views_read_and_restore_the_column() {
        let mut c = Columns::new(&[STREAK, PLAIN], 2);
        c.int_mut("streak").unwrap().copy_from_slice(&[-3, 5]);
        c.int_mut("flag").unwrap()[1] = 7;
        let names: Vec<&str> = c.views().map(|(n, _)| n).collect();
        assert_eq!(names, ["n_hit", "n_no_hit", "flag"]);
        assert_eq!(c.view("n_hit").unwrap().to_vec(), [-3, 0]);
        assert_eq!(c.view("n_no_hit").unwrap().to_vec(), [0, 5]);
        assert_eq!(c.view("flag").unwrap().to_vec(), [0, 7]);
        // a file read back: the column from its views
        let mut back = Columns::new(&[STREAK, PLAIN], 2);
        for i in 0..2 {
            let named = |n: &str| c.view(n).ok().map(|v| v.get(i));
            back.restore_from(i, &named).unwrap();
        }
        assert_eq!(back.int("streak").unwrap(), c.int("streak").unwrap());
        assert_eq!(back.int("flag").unwrap(), [0, 7]);
        // values that no column gives
        let bad = |n: &str| match n {
            "n_hit" => Some(-3),
            "n_no_hit" => Some(2),
            _ => None,
        };
        assert_eq!(
            back.restore_from(0, &bad).unwrap_err(),
            "n_hit = -3, n_no_hit = 2 cannot hold together (n_hit: ; n_no_hit: )"
        );
    }

    #[test]
    fn a_checkpoint_round_trips_and_a_foreign_one_is_refused() {
        let mut c = Columns::new(&[STREAK], 3);
        c.int_mut("streak").unwrap()[2] = 9;
        let saved = c.snapshot();
        let none = BTreeMap::new();
        let mut d = Columns::new(&[STREAK], 3);
        d.restore(&saved, &none, 3).unwrap();
        assert_eq!(d.int("streak").unwrap(), [0, 0, 9]);
        let mut other = Columns::new(&[PLAIN], 3);
        assert!(
            other
                .restore(&saved, &none, 3)
                .unwrap_err()
                .contains("lacks")
        );
        assert!(
            d.restore(&saved, &none, 4)
                .unwrap_err()
                .contains("holds 3 values")
        );
        let none = Columns::default();
        assert_eq!(
            none.view("n_hit").unwrap_err().to_string(),
            "the model keeps no per-particle `n_hit` (it keeps no per-particle columns)"
        );
    }

    const OMEGA: ColumnSpec = ColumnSpec {
        name: "omega",
        summary: "",
        kind: ColumnKind::Real(Hoomd::AngularVelocity),
        views: &[],
    };

    #[test]
    fn real_columns_are_apart_from_the_integer_views_and_round_trip() {
        let mut c = Columns::new(&[STREAK, OMEGA], 2);
        c.real_mut("omega").unwrap()[1] = -0.25;
        assert_eq!(
            c.views().map(|(n, _)| n).collect::<Vec<_>>(),
            ["n_hit", "n_no_hit"]
        );
        let reals: Vec<_> = c.reals().collect();
        assert_eq!(
            reals,
            [("omega", Hoomd::AngularVelocity, &[0.0, -0.25][..])]
        );
        assert!(c.real("streak").is_err(), "an integer column is not real");
        assert!(
            c.view("omega").is_err(),
            "a real column has no integer view"
        );
        let (ints, reals) = (c.snapshot(), c.snapshot_reals());
        assert_eq!(ints.keys().collect::<Vec<_>>(), ["streak"]);
        let mut d = Columns::new(&[STREAK, OMEGA], 2);
        d.restore(&ints, &reals, 2).unwrap();
        assert_eq!(d.real("omega").unwrap(), [0.0, -0.25]);
        assert!(
            d.restore(&ints, &BTreeMap::new(), 2)
                .unwrap_err()
                .contains("omega")
        );
        assert!(d.all_of_len(2) && !Columns::new(&[OMEGA], 3).all_of_len(2));
    }

    #[test]
    fn take_and_put_back() {
        let mut c = Columns::new(&[STREAK], 2);
        let mut v = c.take_int("streak").unwrap();
        v[0] = 4;
        c.put_int("streak", v);
        assert_eq!(c.int("streak").unwrap(), [4, 0]);
    }
}
