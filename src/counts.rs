//! Counts of the front end's expensive computations, kept per thread in unit tests only (the
//! demo's test checks that it computes each thing once); outside tests [`count`] does nothing.
//!
//! Counted where the front end asks the library: [`crate::cmd::surface::compute`],
//! [`crate::cmd::plan::run_plan`], [`crate::cmd::plan::plan_torques`].

/// An expensive computation.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Work {
    /// The singular surface of a robot.
    Surface = 0,
    /// A plan.
    Plan = 1,
    /// The inverse dynamics of a plan.
    Dynamics = 2,
}

#[cfg(test)]
thread_local! {
    static COUNTS: std::cell::Cell<[usize; 3]> = const { std::cell::Cell::new([0; 3]) };
}

/// Counts one `work` on this thread (in unit tests; a no-op otherwise).
#[inline]
pub(crate) fn count(work: Work) {
    #[cfg(test)]
    COUNTS.with(|c| {
        let mut v = c.get();
        v[work as usize] += 1;
        c.set(v);
    });
    #[cfg(not(test))]
    let _ = work;
}

/// How many of each [`Work`] this thread has done so far, indexed by the variant.
#[cfg(test)]
pub(crate) fn counts() -> [usize; 3] {
    COUNTS.with(std::cell::Cell::get)
}
