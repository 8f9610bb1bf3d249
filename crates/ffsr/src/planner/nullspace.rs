//! Gradient projection for redundant arms ([`Method::Nullspace`](super::Method::Nullspace)):
//! RMRC with the pseudo-inverse plus the null-space term that climbs κ,
//! `θ̇ = J⁺ v + (I − J⁺J) k ∇_θκ` ([`crate::redundancy`] derives it). The engine's general
//! path ([`super::engine::CoreN`]) evaluates the law.

use super::engine::{Law, Policy};
use crate::redundancy::NullspaceOptions;

/// The gradient-projection law; no stop rule of its own (a step that blows up or moves too
/// far stops the plan as for `dls`).
pub(super) fn policy(o: &NullspaceOptions) -> Policy {
    Policy {
        law: Law::Nullspace(*o),
        state_rule: None,
        reconfigures: None,
        resolve: true,
        clocked: false,
    }
}
