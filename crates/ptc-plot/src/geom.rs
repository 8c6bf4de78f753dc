//! Backend-independent geometry helpers: data ranges, quantiles, clipping of
//! polylines and polygons to the plotting rectangle, and tick formatting.
//!
//! plotters does not clip elements to a chart's plotting area, and huge
//! coordinates overflow its integer pixel coordinates, so every line and
//! shape is clipped here, in data coordinates, before it is handed over.

/// An axis-aligned rectangle in data coordinates.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Rect {
    /// Smallest x.
    pub x0: f64,
    /// Largest x.
    pub x1: f64,
    /// Smallest y.
    pub y0: f64,
    /// Largest y.
    pub y1: f64,
}

/// Smallest and largest finite value of `values`, or `None` if there is none.
pub fn finite_range<I: IntoIterator<Item = f64>>(values: I) -> Option<(f64, f64)> {
    values
        .into_iter()
        .filter(|v| v.is_finite())
        .fold(None, |acc, v| match acc {
            None => Some((v, v)),
            Some((lo, hi)) => Some((lo.min(v), hi.max(v))),
        })
}

/// Union of two optional ranges.
pub fn union(a: Option<(f64, f64)>, b: Option<(f64, f64)>) -> Option<(f64, f64)> {
    match (a, b) {
        (Some(a), Some(b)) => Some((a.0.min(b.0), a.1.max(b.1))),
        (a, None) => a,
        (None, b) => b,
    }
}

/// The `p`-quantile (`0 ≤ p ≤ 1`, linear interpolation) of the finite
/// values, or `None` if there are none.
pub fn quantile(values: &[f64], p: f64) -> Option<f64> {
    let mut v: Vec<f64> = values.iter().copied().filter(|x| x.is_finite()).collect();
    if v.is_empty() {
        return None;
    }
    let p = if p.is_finite() {
        p.clamp(0.0, 1.0)
    } else {
        0.5
    };
    let pos = p * (v.len() - 1) as f64;
    let i = (pos.floor() as usize).min(v.len() - 1);
    let f = pos - i as f64;
    // the `i`-th and `(i + 1)`-th smallest values, as a sort would place them, found in
    // linear time: a selection puts the `i`-th in place and the larger ones after it
    let (_, &mut lo, above) = v.select_nth_unstable_by(i, f64::total_cmp);
    let hi = above.iter().copied().min_by(f64::total_cmp).unwrap_or(lo);
    Some(lo + (hi - lo) * f)
}

/// Widens `(lo, hi)` by `frac` of its span on each side; a degenerate range
/// (`lo == hi`) becomes a small interval around the value. Always returns a
/// finite range with `lo < hi`.
pub fn pad(range: Option<(f64, f64)>, frac: f64) -> (f64, f64) {
    let (lo, hi) = match range {
        Some((lo, hi)) if lo.is_finite() && hi.is_finite() => (lo.min(hi), lo.max(hi)),
        _ => return (0.0, 1.0),
    };
    let span = hi - lo;
    if span <= 0.0 || !span.is_finite() || span < 1e-12 * lo.abs().max(hi.abs()) {
        let m = 0.5 * (lo + hi);
        let d = if m == 0.0 { 1.0 } else { 0.1 * m.abs() };
        return (m - d, m + d);
    }
    let p = (span * frac).min(f64::MAX / 4.0);
    let (a, b) = (lo - p, hi + p);
    if a.is_finite() && b.is_finite() {
        (a, b)
    } else {
        (lo, hi)
    }
}

/// A clipped segment: its end points and whether each end was moved.
pub type ClippedSegment = ((f64, f64), (f64, f64), bool, bool);

/// Clips the segment `a`–`b` to `r` (Liang–Barsky). Returns the clipped end
/// points and whether each end was moved.
pub fn clip_segment(a: (f64, f64), b: (f64, f64), r: &Rect) -> Option<ClippedSegment> {
    let (dx, dy) = (b.0 - a.0, b.1 - a.1);
    let mut t0 = 0.0_f64;
    let mut t1 = 1.0_f64;
    for (p, q) in [
        (-dx, a.0 - r.x0),
        (dx, r.x1 - a.0),
        (-dy, a.1 - r.y0),
        (dy, r.y1 - a.1),
    ] {
        if p == 0.0 {
            if q < 0.0 {
                return None;
            }
        } else {
            let t = q / p;
            if p < 0.0 {
                t0 = t0.max(t);
            } else {
                t1 = t1.min(t);
            }
            if t0 > t1 {
                return None;
            }
        }
    }
    if !(t0.is_finite() && t1.is_finite()) {
        return None;
    }
    let pa = if t0 > 0.0 {
        (a.0 + t0 * dx, a.1 + t0 * dy)
    } else {
        a
    };
    let pb = if t1 < 1.0 {
        (a.0 + t1 * dx, a.1 + t1 * dy)
    } else {
        b
    };
    Some((pa, pb, t0 > 0.0, t1 < 1.0))
}

/// Splits the polyline through `(x[i], y[i])` into the pieces visible inside
/// `r`. Points with a non-finite coordinate are skipped and break the line
/// (a gap, not a bridge). A visible point with no visible neighbour comes
/// back as a one-point piece, so that callers can draw it as a dot.
pub fn clip_polyline(x: &[f64], y: &[f64], r: &Rect) -> Vec<Vec<(f64, f64)>> {
    clip_polyline_with::<true>(x, y, r)
}

/// [`clip_polyline`]; `INSIDE_SHORTCUT` false clips every segment with [`clip_segment`] (the
/// test's reference for the shortcut).
fn clip_polyline_with<const INSIDE_SHORTCUT: bool>(
    x: &[f64],
    y: &[f64],
    r: &Rect,
) -> Vec<Vec<(f64, f64)>> {
    let n = x.len().min(y.len());
    let inside = |p: (f64, f64)| p.0 >= r.x0 && p.0 <= r.x1 && p.1 >= r.y0 && p.1 <= r.y1;
    let mut out: Vec<Vec<(f64, f64)>> = Vec::new();
    let mut cur: Vec<(f64, f64)> = Vec::new();
    let mut prev: Option<(f64, f64)> = None;
    let flush = |cur: &mut Vec<(f64, f64)>, out: &mut Vec<Vec<(f64, f64)>>| {
        if !cur.is_empty() {
            out.push(std::mem::take(cur));
        }
    };
    for i in 0..n {
        let p = (x[i], y[i]);
        if !(p.0.is_finite() && p.1.is_finite()) {
            flush(&mut cur, &mut out);
            prev = None;
            continue;
        }
        match prev {
            None => {
                if inside(p) {
                    cur.push(p);
                }
            }
            // a segment with both ends inside is itself (what `clip_segment` returns for it),
            // without its four divisions
            Some(a) if INSIDE_SHORTCUT && inside(a) && inside(p) => {
                if cur.is_empty() {
                    cur.push(a);
                }
                cur.push(p);
            }
            Some(a) => match clip_segment(a, p, r) {
                None => flush(&mut cur, &mut out),
                Some((ca, cb, moved_a, moved_b)) => {
                    if moved_a || cur.is_empty() {
                        flush(&mut cur, &mut out);
                        cur.push(ca);
                    }
                    cur.push(cb);
                    if moved_b {
                        flush(&mut cur, &mut out);
                    }
                }
            },
        }
        prev = Some(p);
    }
    flush(&mut cur, &mut out);
    out
}

/// Clips a closed polygon to `r` (Sutherland–Hodgman). Returns an empty
/// vector if nothing is visible.
pub fn clip_polygon(poly: &[(f64, f64)], r: &Rect) -> Vec<(f64, f64)> {
    type Edge = (
        fn(&Rect, (f64, f64)) -> bool,
        fn(&Rect, (f64, f64), (f64, f64)) -> (f64, f64),
    );
    fn lerp_x(a: (f64, f64), b: (f64, f64), x: f64) -> (f64, f64) {
        (x, a.1 + (b.1 - a.1) * (x - a.0) / (b.0 - a.0))
    }
    fn lerp_y(a: (f64, f64), b: (f64, f64), y: f64) -> (f64, f64) {
        (a.0 + (b.0 - a.0) * (y - a.1) / (b.1 - a.1), y)
    }
    let edges: [Edge; 4] = [
        (|r, p| p.0 >= r.x0, |r, a, b| lerp_x(a, b, r.x0)),
        (|r, p| p.0 <= r.x1, |r, a, b| lerp_x(a, b, r.x1)),
        (|r, p| p.1 >= r.y0, |r, a, b| lerp_y(a, b, r.y0)),
        (|r, p| p.1 <= r.y1, |r, a, b| lerp_y(a, b, r.y1)),
    ];
    let mut pts: Vec<(f64, f64)> = poly
        .iter()
        .copied()
        .filter(|p| p.0.is_finite() && p.1.is_finite())
        .collect();
    for (inside, cross) in edges {
        if pts.is_empty() {
            break;
        }
        let input = std::mem::take(&mut pts);
        let mut s = *input.last().expect("non-empty");
        for &e in &input {
            match (inside(r, e), inside(r, s)) {
                (true, true) => pts.push(e),
                (true, false) => {
                    pts.push(cross(r, s, e));
                    pts.push(e);
                }
                (false, true) => pts.push(cross(r, s, e)),
                (false, false) => {}
            }
            s = e;
        }
    }
    pts
}

/// Number of decimals that tick labels need on an axis spanning `span`
/// with roughly `n_ticks` ticks.
pub fn tick_decimals(span: f64, n_ticks: usize) -> usize {
    if !(span.is_finite() && span > 0.0) {
        return 2;
    }
    let step = span / n_ticks.max(1) as f64;
    (-step.log10().floor()).clamp(0.0, 12.0) as usize
}

/// Formats a tick value: fixed notation with `decimals` decimals for
/// moderate magnitudes, scientific notation for very large or very small
/// ones; never prints "-0".
pub fn format_tick(v: f64, decimals: usize, span: f64) -> String {
    if !v.is_finite() {
        return String::new();
    }
    let big = v.abs().max(span.abs());
    let s = if big >= 1e5 || (big < 1e-3 && big > 0.0) {
        if v == 0.0 {
            "0".to_string()
        } else {
            format!("{v:.1e}")
        }
    } else {
        format!("{v:.decimals$}")
    };
    if s.starts_with('-') && s[1..].chars().all(|c| c == '0' || c == '.') {
        s[1..].to_string()
    } else {
        s
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const R: Rect = Rect {
        x0: 0.0,
        x1: 10.0,
        y0: -1.0,
        y1: 1.0,
    };

    #[test]
    fn ranges_and_quantiles() {
        assert_eq!(
            finite_range([f64::NAN, 3.0, -2.0, f64::INFINITY]),
            Some((-2.0, 3.0))
        );
        assert_eq!(finite_range([f64::NAN]), None);
        assert_eq!(quantile(&[1.0, 2.0, 3.0, f64::NAN], 0.5), Some(2.0));
        assert_eq!(quantile(&[], 0.5), None);
        assert_eq!(pad(Some((0.0, 10.0)), 0.1), (-1.0, 11.0));
        assert_eq!(pad(Some((5.0, 5.0)), 0.1), (4.5, 5.5));
        assert_eq!(pad(None, 0.1), (0.0, 1.0));
        let (a, b) = pad(Some((-f64::MAX, f64::MAX)), 0.05);
        assert!(a.is_finite() && b.is_finite() && a < b);
    }

    #[test]
    fn polyline_clipping() {
        // Inside, spike out of the top, back inside.
        let x = [0.0, 1.0, 2.0, 3.0, 4.0];
        let y = [0.0, 0.5, 1e300, 0.5, 0.0];
        let pieces = clip_polyline(&x, &y, &R);
        assert_eq!(pieces.len(), 2);
        assert_eq!(pieces[0][0], (0.0, 0.0));
        assert!((pieces[0].last().unwrap().1 - 1.0).abs() < 1e-9);
        assert_eq!(*pieces[1].last().unwrap(), (4.0, 0.0));
        // NaN breaks the line; an isolated point stays as a dot.
        let y = [0.0, f64::NAN, 0.2, f64::NAN, 0.3];
        let pieces = clip_polyline(&x, &y, &R);
        assert_eq!(
            pieces,
            vec![vec![(0.0, 0.0)], vec![(2.0, 0.2)], vec![(4.0, 0.3)]]
        );
        assert!(clip_polyline(&[], &[], &R).is_empty());
        assert!(clip_polyline(&[20.0, 30.0], &[0.0, 0.0], &R).is_empty());
    }

    /// A small deterministic generator for the comparisons below.
    fn lcg(seed: &mut u64) -> f64 {
        *seed = seed
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (*seed >> 11) as f64 / (1u64 << 53) as f64
    }

    /// The selection gives the values of a full sort, bit for bit: with ties, both zeros,
    /// non-finite values and every quantile from 0 to 1, including the ends.
    #[test]
    fn quantile_equals_the_sorted_definition() {
        fn sorted_quantile(values: &[f64], p: f64) -> Option<f64> {
            let mut v: Vec<f64> = values.iter().copied().filter(|x| x.is_finite()).collect();
            if v.is_empty() {
                return None;
            }
            v.sort_by(f64::total_cmp);
            let pos = p.clamp(0.0, 1.0) * (v.len() - 1) as f64;
            let i = pos.floor() as usize;
            let j = (i + 1).min(v.len() - 1);
            Some(v[i] + (v[j] - v[i]) * (pos - i as f64))
        }
        let mut seed = 3;
        for len in [1usize, 2, 3, 7, 100, 1001] {
            for round in 0..20 {
                let v: Vec<f64> = (0..len)
                    .map(|k| match (k + round) % 9 {
                        0 => 0.0,
                        1 => -0.0,
                        2 => f64::NAN,
                        3 => 1.5,
                        4 => f64::INFINITY,
                        _ => (lcg(&mut seed) - 0.5) * 1e3,
                    })
                    .collect();
                for p in [0.0, 0.005, 0.25, 0.5, 0.7, 0.995, 1.0, lcg(&mut seed)] {
                    let (a, b) = (quantile(&v, p), sorted_quantile(&v, p));
                    assert_eq!(
                        a.map(f64::to_bits),
                        b.map(f64::to_bits),
                        "{len} values, p = {p}"
                    );
                }
            }
        }
    }

    /// Skipping the clipping arithmetic for segments inside the rectangle changes nothing: the
    /// pieces equal those of clipping every segment, for random walks that leave and re-enter
    /// the rectangle, touch its edges exactly and have gaps.
    #[test]
    fn inside_segments_need_no_clipping() {
        let mut pieces = 0;
        let mut seed = 11;
        for round in 0..300 {
            let n = 1 + round % 60;
            let (mut x, mut y) = (Vec::new(), Vec::new());
            let (mut px, mut py) = (5.0, 0.0);
            for k in 0..n {
                px += (lcg(&mut seed) - 0.3) * 3.0;
                py += (lcg(&mut seed) - 0.5) * 1.5;
                let snap = lcg(&mut seed);
                let yy = if snap < 0.1 {
                    R.y1
                } else if snap < 0.15 {
                    f64::NAN
                } else {
                    py
                };
                x.push(if k % 13 == 5 { R.x0 } else { px });
                y.push(yy);
            }
            let clipped = clip_polyline(&x, &y, &R);
            assert_eq!(
                clipped,
                clip_polyline_with::<false>(&x, &y, &R),
                "{x:?} {y:?}"
            );
            pieces += clipped.len();
        }
        // the walks do leave the rectangle and come back: more pieces than walks
        assert!(pieces > 600, "{pieces} pieces");
    }

    #[test]
    fn polygon_clipping() {
        let sq = [(-5.0, -5.0), (5.0, -5.0), (5.0, 5.0), (-5.0, 5.0)];
        let c = clip_polygon(&sq, &R);
        assert!(!c.is_empty());
        assert!(c
            .iter()
            .all(|p| p.0 >= 0.0 && p.0 <= 5.0 && p.1 >= -1.0 && p.1 <= 1.0));
        assert!(clip_polygon(&[(20.0, 0.0), (21.0, 0.0), (21.0, 1.0)], &R).is_empty());
    }

    #[test]
    fn ticks() {
        assert_eq!(tick_decimals(90.0, 6), 0);
        assert_eq!(tick_decimals(0.5, 6), 2);
        assert_eq!(format_tick(-0.0001, 1, 2.0), "0.0");
        assert_eq!(format_tick(15.0, 0, 90.0), "15");
        assert_eq!(format_tick(200000.0, 0, 1e6), "2.0e5");
    }
}
