//! The fuzz targets' numbers: usually inside a range, sometimes any f64.

use arbitrary::Arbitrary;

/// A number: usually `lo..hi` (log-spaced for positive ranges), sometimes any f64.
#[derive(Debug, Arbitrary)]
pub enum Num {
    In(u16),
    Any(f64),
}

impl Num {
    pub fn lin(&self, lo: f64, hi: f64) -> f64 {
        match *self {
            Num::In(u) => lo + (hi - lo) * f64::from(u) / f64::from(u16::MAX),
            Num::Any(v) => v,
        }
    }
    pub fn log(&self, lo: f64, hi: f64) -> f64 {
        match *self {
            Num::In(u) => lo * (hi / lo).powf(f64::from(u) / f64::from(u16::MAX)),
            Num::Any(v) => v,
        }
    }
}

