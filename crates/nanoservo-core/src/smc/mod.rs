//! The sliding-mode controllers and their parts.
//!
//! | module | paper |
//! |---|---|
//! | [`jet`], [`manifold`] | eq. (19)-(22): the recursive terminal manifold and its derivatives |
//! | [`reaching`] | eq. (23)-(28): the reaching laws |
//! | [`design_model`], [`observer`] | eq. (1), (29), (33); derivative estimates |
//! | [`core`] | eq. (12), (30)-(33): sensing, TDE, `1/B(s)`, inverse hysteresis, actuation |
//! | [`fotsmc`] | the proposed controller |
//! | [`lsmc`] | the linear SMC benchmark of section 5.3 |
//! | [`stability`] | eq. (49)-(56) |
//!
//! Dependencies run one way: `jet` → `manifold`; `filter` → `reaching` → `stability`;
//! `design_model`, `observer` → `core` → `fotsmc`, `lsmc`.

pub mod core;
pub mod design_model;
pub mod fotsmc;
pub mod jet;
pub mod lsmc;
pub mod manifold;
pub mod observer;
pub mod reaching;
pub mod stability;

pub use self::core::{
    DisturbanceEstimate, InverseHysteresis, MAX_DELAY, Sensing, SmcCore, SmcCoreParams,
};
pub use crate::limits::MAX_ORDER;
pub use fotsmc::{Fotsmc, FotsmcParams};
pub use lsmc::{Lsmc, LsmcLaw, LsmcParams};
