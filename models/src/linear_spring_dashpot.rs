//! The linear spring-dashpot contact (SPEC §3).

use discflow_core::error::{non_negative, positive};
use discflow_core::{ContactLaw, FieldError, NormalSpring, PluginInfo, PluginKind, inventory};
use serde::{Deserialize, Serialize};

/// `F = (stiffness / d_ij²) · delta − damping · v_n` along the contact
/// normal: a linear spring of stiffness `eps / d_ij²` (units of the
/// reference disc: `eps` is the energy unit) and a normal dashpot `b`.
/// Fixed objects act as a mirror image, so a disc of diameter `d` pressing a
/// wall by `delta` feels `2 eps delta / d² − 2 b v_n` (SPEC §3).
///
/// For two discs of reduced mass `μ` the damping ratio is
/// `ζ = b / (2 sqrt(k μ))` with `k = eps / d_ij²`, and a head-on collision
/// has the coefficient of restitution `exp(−π ζ / sqrt(1 − ζ²))`.
///
/// ```toml
/// contact = { type = "LinearSpringDashpot", stiffness = 1.0, damping = 0.5 }
/// ```
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LinearSpringDashpot {
    /// `eps` (paper: 1, the energy unit).
    #[serde(default = "one")]
    pub stiffness: f64,
    /// `b` (paper: `b* = 0.5`).
    pub damping: f64,
}

fn one() -> f64 {
    1.0
}

#[typetag::serde]
impl ContactLaw for LinearSpringDashpot {
    #[inline(always)]
    fn normal_force(&self, delta: f64, d_ij: f64, v_n: f64, damping_scale: f64) -> f64 {
        self.stiffness / (d_ij * d_ij) * delta - self.damping * damping_scale * v_n
    }

    fn contact_time(&self, mass: f64, d: f64) -> Option<f64> {
        // two equal discs: reduced mass m/2, spring eps/d²
        let omega = (self.stiffness / (d * d) / (0.5 * mass)).sqrt();
        Some(std::f64::consts::PI / omega)
    }

    fn validate(&self) -> Result<(), FieldError> {
        positive("stiffness", self.stiffness)?;
        non_negative("damping", self.damping)
    }

    #[inline(always)]
    fn stiffness_and_damping(&self, d_ij: f64) -> Option<NormalSpring> {
        Some(NormalSpring {
            stiffness: self.stiffness / (d_ij * d_ij),
            damping: self.damping,
        })
    }
}

inventory::submit! {
    PluginInfo {
        kind: PluginKind::Contact,
        name: "LinearSpringDashpot",
        summary: "linear spring (eps/d_ij²)·delta plus normal damping b; walls as a mirror image (SPEC §3)",
        example: "type = \"LinearSpringDashpot\"\nstiffness = 1.0   # optional, default 1 (eps)\ndamping = 0.5",
    }
}
