//! Branch tracing (Sec. 4, Step 4): predictor–corrector continuation along `M = 0` from the
//! sweep roots, cut at the `±π` seams.

use super::closed_form::{ROOT_TOLERANCE, SingularFunction};
use super::grid::{grid_point, wrap};
use crate::angle::angle_diff;
use std::f64::consts::PI;

/// Predictor–corrector continuation along `M = 0`, seeded by the sweep roots.
pub(super) struct Tracer<'a> {
    pub(super) m: &'a SingularFunction,
    pub(super) n: usize,
    pub(super) columns: &'a [Vec<f64>],
    pub(super) h0: f64,
}

type P = (f64, f64);

impl Tracer<'_> {
    /// Unit tangent `(−∂M/∂θ2, ∂M/∂θ1)/|∇M|` (a consistent orientation along each curve).
    fn tangent(&self, p: P) -> Option<P> {
        let (g1, g2) = self.m.gradient(p.0, p.1);
        let norm = g1.hypot(g2);
        (norm > 0.0 && norm.is_finite()).then(|| (-g2 / norm, g1 / norm))
    }

    /// Newton projection onto `M = 0` (minimum-norm steps `−M ∇M/|∇M|²`).
    fn correct(&self, mut p: P) -> Option<P> {
        for _ in 0..16 {
            let f = self.m.value(p.0, p.1);
            let (g1, g2) = self.m.gradient(p.0, p.1);
            let g = g1 * g1 + g2 * g2;
            if g == 0.0 || !g.is_finite() {
                return None;
            }
            let d = (f * g1 / g, f * g2 / g);
            p = (p.0 - d.0, p.1 - d.1);
            if d.0.hypot(d.1) <= 1e-13 {
                return Some(p);
            }
        }
        None
    }

    /// Traces one closed curve from `seed` (unwrapped coordinates), marking the sweep roots it
    /// passes through. Stops when it comes back to the seed (returns `true`), or after a length
    /// no closed curve of a first-harmonic `M` reaches (then the polyline is left open).
    fn trace(&self, seed: P, visited: &mut [Vec<bool>]) -> (Vec<P>, bool) {
        let h0 = self.h0;
        let max_length = 64.0 * PI;
        let Some(t_seed) = self.tangent(seed) else { return (vec![seed], false) };
        let mut pts = vec![seed];
        let (mut x, mut t, mut h, mut length) = (seed, t_seed, h0, 0.0);
        while length < max_length {
            let pred = (x.0 + h * t.0, x.1 + h * t.1);
            let next = self.correct(pred).and_then(|y| {
                let ty = self.tangent(y)?;
                let moved = (y.0 - x.0).hypot(y.1 - x.1);
                let drift = (y.0 - pred.0).hypot(y.1 - pred.1);
                // Reject jumps onto another branch: small correction, tangent turned < 30°.
                (drift <= 0.3 * h && moved >= 0.5 * h && ty.0 * t.0 + ty.1 * t.1 >= 0.866)
                    .then_some((y, ty))
            });
            let Some((y, ty)) = next else {
                h *= 0.5;
                if h < 1e-9 * h0 {
                    break;
                }
                continue;
            };
            // Back at the seed (modulo 2π in both angles, same direction)?
            if length >= 3.0 * h0 {
                let s = (
                    seed.0 + 2.0 * PI * ((y.0 - seed.0) / (2.0 * PI)).round(),
                    seed.1 + 2.0 * PI * ((y.1 - seed.1) / (2.0 * PI)).round(),
                );
                let v = (y.0 - x.0, y.1 - x.1);
                let w = (s.0 - x.0, s.1 - x.1);
                let vv = v.0 * v.0 + v.1 * v.1;
                let tau = (w.0 * v.0 + w.1 * v.1) / vv;
                let perp = (w.0 - tau * v.0).hypot(w.1 - tau * v.1);
                if (0.0..=1.0).contains(&tau)
                    && perp <= 0.25 * h0
                    && v.0 * t_seed.0 + v.1 * t_seed.1 > 0.0
                {
                    self.mark(x, s, visited);
                    pts.push(s);
                    return (pts, true);
                }
            }
            self.mark(x, y, visited);
            length += (y.0 - x.0).hypot(y.1 - x.1);
            pts.push(y);
            (x, t) = (y, ty);
            h = (2.0 * h).min(h0);
        }
        (pts, false)
    }

    /// Marks the sweep roots on the columns crossed by the chord `p → q`.
    fn mark(&self, p: P, q: P, visited: &mut [Vec<bool>]) {
        let n = self.n as f64;
        // Column j sits at u = j (mod n), u = (θ1 + π) n / 2π.
        let u = |t: f64| (t + PI) * n / (2.0 * PI);
        let (ua, ub) = (u(p.0), u(q.0));
        let (lo, hi) = (ua.min(ub), ua.max(ub));
        let mut k = lo.floor() as i64 + 1;
        while (k as f64) <= hi {
            let j = k.rem_euclid(self.n as i64) as usize;
            let t1 = grid_point(j, self.n);
            let tau = if ub != ua { (k as f64 - ua) / (ub - ua) } else { 0.0 };
            let sec = self.m.section(t1);
            let mut t2 = p.1 + tau * (q.1 - p.1);
            for _ in 0..8 {
                let d = sec.d_theta2(t2);
                if d == 0.0 {
                    break;
                }
                t2 -= sec.value(t2) / d;
            }
            let t2 = wrap(t2);
            let col = &self.columns[j];
            if let Some((i, _)) = col
                .iter()
                .enumerate()
                .map(|(i, &r)| (i, angle_diff(r, t2).abs()))
                .min_by(|a, b| a.1.total_cmp(&b.1))
                .filter(|&(_, d)| d <= 1e-6)
            {
                visited[j][i] = true;
            }
            k += 1;
        }
    }

    pub(super) fn trace_all(&self) -> Vec<Vec<P>> {
        let mut visited: Vec<Vec<bool>> =
            self.columns.iter().map(|c| vec![false; c.len()]).collect();
        let mut out = Vec::new();
        for j in 0..self.n {
            for i in 0..self.columns[j].len() {
                if visited[j][i] {
                    continue;
                }
                visited[j][i] = true;
                let (curve, closed) =
                    self.trace((grid_point(j, self.n), self.columns[j][i]), &mut visited);
                out.extend(self.split_at_seams(&curve, closed));
            }
        }
        out
    }

    /// Cuts an unwrapped polyline into pieces inside `[−π, π]²`, adding the exact boundary
    /// points where it crosses `θ1 = ±π` or `θ2 = ±π`. For a `closed` curve the pieces before
    /// the first and after the last crossing are one piece (through the seed).
    fn split_at_seams(&self, curve: &[P], closed: bool) -> Vec<Vec<P>> {
        let cell = |t: f64| ((t + PI) / (2.0 * PI)).floor();
        let mut pieces = Vec::new();
        let Some(&first) = curve.first() else { return pieces };
        let mut c = (cell(first.0), cell(first.1));
        // Clamped to the square: a boundary point found by Newton next to a corner can land
        // a rounding step (~1e-12) outside it.
        let shift = |p: P, c: (f64, f64)| {
            ((p.0 - 2.0 * PI * c.0).clamp(-PI, PI), (p.1 - 2.0 * PI * c.1).clamp(-PI, PI))
        };
        let mut piece = vec![shift(first, c)];
        for w in curve.windows(2) {
            let (p, q) = (w[0], w[1]);
            loop {
                let cq = (cell(q.0), cell(q.1));
                if cq == c {
                    break;
                }
                // The first boundary the chord crosses, as a fraction of the chord.
                let cross = |a: f64, b: f64, ca: f64, cb: f64| {
                    if ca == cb {
                        return None;
                    }
                    let bound = -PI + 2.0 * PI * ca.max(cb);
                    Some(((bound - a) / (b - a), bound))
                };
                let x1 = cross(p.0, q.0, c.0, cq.0);
                let x2 = cross(p.1, q.1, c.1, cq.1);
                let (on_theta1, tau, bound) = match (x1, x2) {
                    (Some(a), Some(b)) if b.0 < a.0 => (false, b.0, b.1),
                    (Some(a), _) => (true, a.0, a.1),
                    (None, Some(b)) => (false, b.0, b.1),
                    (None, None) => unreachable!("the cells differ"),
                };
                let point = self.boundary_point(p, q, tau, on_theta1, bound);
                piece.push(shift(point, c));
                let dir = |a: f64, b: f64| if b > a { 1.0 } else { -1.0 };
                if on_theta1 {
                    c.0 += dir(p.0, q.0);
                } else {
                    c.1 += dir(p.1, q.1);
                }
                if piece.len() >= 2 {
                    pieces.push(std::mem::take(&mut piece));
                } else {
                    piece.clear();
                }
                piece.push(shift(point, c));
            }
            let s = shift(q, c);
            if piece.last() != Some(&s) {
                piece.push(s);
            }
        }
        if closed && !pieces.is_empty() {
            // The open end runs into the seed, where the first piece starts.
            let first = pieces.remove(0);
            piece.extend_from_slice(&first[1..]);
        }
        if piece.len() >= 2 {
            pieces.push(piece);
        }
        // Every corner of the square is a root (M(±π, ±π) = 0), so curves run through corners,
        // where the two seams are crossed at once; rounding decides which first and can leave
        // two consecutive points on opposite sides of the square. Cut pieces there.
        let mut cut = Vec::with_capacity(pieces.len());
        for pc in pieces {
            let mut cur: Vec<P> = Vec::with_capacity(pc.len());
            for p in pc {
                if let Some(&q) = cur.last()
                    && ((p.0 - q.0).abs() > PI || (p.1 - q.1).abs() > PI)
                {
                    if cur.len() >= 2 {
                        cut.push(std::mem::take(&mut cur));
                    } else {
                        cur.clear();
                    }
                }
                cur.push(p);
            }
            if cur.len() >= 2 {
                cut.push(cur);
            }
        }
        let mut pieces = cut;
        // A curve through a corner of the square, or starting on a seam, leaves pieces of
        // zero extent: nothing to draw.
        pieces.retain(|pc| pc.iter().any(|q| (q.0 - pc[0].0).hypot(q.1 - pc[0].1) > 1e-9));
        pieces
    }

    /// The point of `M = 0` on the boundary line (`θ1 = bound` or `θ2 = bound`) near the chord
    /// point at `tau`: Newton along the line, kept only if it stays near the chord.
    fn boundary_point(&self, p: P, q: P, tau: f64, on_theta1: bool, bound: f64) -> P {
        let lerp = |a: f64, b: f64| a + tau * (b - a);
        let (mut x, lo, hi) = if on_theta1 {
            (lerp(p.1, q.1), p.1.min(q.1), p.1.max(q.1))
        } else {
            (lerp(p.0, q.0), p.0.min(q.0), p.0.max(q.0))
        };
        let guess = x;
        let at = |x: f64| if on_theta1 { (bound, x) } else { (x, bound) };
        for _ in 0..20 {
            let pt = at(x);
            let f = self.m.value(pt.0, pt.1);
            let d =
                if on_theta1 { self.m.d_theta2(pt.0, pt.1) } else { self.m.d_theta1(pt.0, pt.1) };
            if f == 0.0 || d == 0.0 {
                break;
            }
            let step = f / d;
            x -= step;
            if step.abs() <= ROOT_TOLERANCE {
                break;
            }
        }
        let slack = self.h0;
        if x.is_finite() && x >= lo - slack && x <= hi + slack { at(x) } else { at(guess) }
    }
}
