//! The Cundall–Strack friction law: a tangential spring with a Coulomb cap.

use discflow_core::error::{FieldError, non_negative};

use discflow_core::{FrictionLaw, NormalSpring, PluginInfo, PluginKind, inventory};
use serde::{Deserialize, Serialize};

/// Cundall and Strack's tangential spring (Géotechnique 29, 47, 1979), as
/// LAMMPS's `pair gran/hooke/history` has it.
///
/// Each contact keeps a tangential displacement `ξ`, 0 when it forms:
/// every step `ξ += v_t dt` (`v_t` the slip speed at the contact point,
/// rotation included), and the tangential force is
/// `F_t = −k_t ξ − b_t v_t` with `k_t = stiffness_ratio · k_n` and
/// `b_t = damping_ratio · b_n` (`k_n`, `b_n` the normal law's spring and
/// dashpot at the contact; LAMMPS's defaults `k_t = 2/7 k_n`,
/// `γ_t = γ_n / 2`). It is capped by Coulomb's law at `μ |F_n|` (`F_n`
/// the whole normal force, elastic and damped); when capped, the contact
/// slides and `ξ` is rescaled so that `k_t |ξ| = μ |F_n|`. LAMMPS instead
/// rescales `ξ` so that the spring and the dashpot together make the cap,
/// which differs only while a damped contact slides.
///
/// With `rolling = μ_r > 0` a second spring resists rolling: its
/// displacement `ψ` grows by the rolling speed `v_r dt`, its force
/// `F_r = −k_t ψ` is capped at `μ_r |F_n|` the same way, and it acts as the
/// torque `R F_r` (`R` the reduced radius): a disc rolling on a floor
/// slows at `(2/3) μ_r g` and stops.
///
/// In two dimensions `ξ` and `ψ` are numbers along the current tangent, so
/// no rotation of the history into the tangent plane is needed. The history
/// is dropped when the contact opens.
///
/// ```toml
/// friction = { type = "CundallStrack", mu = 0.5 }
/// ```
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CundallStrack {
    /// Coulomb's coefficient `μ`.
    pub mu: f64,
    /// `k_t / k_n` (LAMMPS: 2/7).
    #[serde(default = "two_sevenths")]
    pub stiffness_ratio: f64,
    /// `b_t / b_n` (LAMMPS: `γ_t = γ_n / 2`).
    #[serde(default = "half")]
    pub damping_ratio: f64,
    /// The rolling-resistance coefficient `μ_r` (0: none).
    #[serde(default)]
    pub rolling: f64,
}

fn two_sevenths() -> f64 {
    2.0 / 7.0
}

fn half() -> f64 {
    0.5
}

/// A spring `x` of stiffness `k` driven at speed `v` for `dt`, with dashpot
/// `b`, capped at `cap`: its force, and `x` updated (rescaled to the cap
/// when it slides). (A branch-free form of this, which always divides,
/// ran the frictional hopper slower: most contacts stick, and the branch
/// is guessed.)
#[inline(always)]
fn capped_spring(x: &mut f64, v: f64, k: f64, b: f64, cap: f64, dt: f64) -> f64 {
    *x += v * dt;
    let f = -k * *x - b * v;
    if f.abs() <= cap {
        return f;
    }
    *x = if k > 0.0 { (cap / k).copysign(*x) } else { 0.0 };
    cap.copysign(f)
}

#[typetag::serde]
impl FrictionLaw for CundallStrack {
    #[inline(always)]
    fn tangential_force(
        &self,
        history: &mut [f64; 2],
        v_t: f64,
        f_n: f64,
        normal: NormalSpring,
        dt: f64,
    ) -> f64 {
        capped_spring(
            &mut history[0],
            v_t,
            self.stiffness_ratio * normal.stiffness,
            self.damping_ratio * normal.damping,
            self.mu * f_n.abs(),
            dt,
        )
    }

    fn resists_rolling(&self) -> bool {
        self.rolling > 0.0
    }

    #[inline(always)]
    fn rolling_force(
        &self,
        history: &mut [f64; 2],
        v_r: f64,
        f_n: f64,
        normal: NormalSpring,
        dt: f64,
    ) -> f64 {
        capped_spring(
            &mut history[1],
            v_r,
            self.stiffness_ratio * normal.stiffness,
            0.0,
            self.rolling * f_n.abs(),
            dt,
        )
    }

    fn validate(&self) -> Result<(), FieldError> {
        for (name, v) in [
            ("mu", self.mu),
            ("stiffness_ratio", self.stiffness_ratio),
            ("damping_ratio", self.damping_ratio),
            ("rolling", self.rolling),
        ] {
            non_negative(name, v)?;
        }
        Ok(())
    }

    /// Two equal discs stuck together: the slip speed obeys
    /// `dv_t/dt = −6 k_t ξ / m` (`I = m d²/8`), a spring of angular frequency
    /// `sqrt(6 k_t / m)`; rolling, `sqrt(k_t / m)`. Against a wall the
    /// mirror-image spring gives the same frequency.
    fn tangential_time(&self, mass: f64, _d: f64, normal: NormalSpring) -> Option<f64> {
        let k_t = self.stiffness_ratio * normal.stiffness;
        (k_t > 0.0).then(|| std::f64::consts::PI / (6.0 * k_t / mass).sqrt())
    }
}

inventory::submit! {
    PluginInfo {
        kind: PluginKind::Friction,
        name: "CundallStrack",
        summary: "tangential spring with a Coulomb cap per contact, rotation, optional rolling resistance (LAMMPS gran/hooke/history defaults)",
        example: "type = \"CundallStrack\"\nmu = 0.5\nstiffness_ratio = 0.2857142857142857   # optional: k_t / k_n, default 2/7\ndamping_ratio = 0.5   # optional: b_t / b_n, default 1/2\nrolling = 0.0   # optional: rolling-resistance coefficient",
    }
}
