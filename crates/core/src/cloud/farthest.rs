//! Farthest-point sampling, shared by the contact sampling of `detect` (`--sampling fps`) and the
//! network's grouping (the model crate), which needs it bit-identical to the plain algorithm.

/// Farthest-point sampling from point `start` (squared distances, the first maximum wins), on
/// coordinate columns with 16 independent argmax lanes so the inner loop vectorises (two AVX2
/// registers, two dependency chains per step: 8 lanes ran at 0.8× the speed). `m` picks (at
/// most the point count) are written to `out`; `dist` is scratch. Also compiled for AVX2 and
/// chosen at run time (the same IEEE operations in wider registers: the same picks).
#[multiversion::multiversion(targets("x86_64+avx2"))]
pub fn farthest_points_into(
    xs: &[f32],
    ys: &[f32],
    zs: &[f32],
    start: usize,
    m: usize,
    dist: &mut Vec<f32>,
    out: &mut Vec<usize>,
) {
    const L: usize = 16;
    let n = xs.len();
    assert!(ys.len() == n && zs.len() == n);
    dist.clear();
    dist.resize(n, f32::INFINITY);
    out.clear();
    let full = n / L * L;
    let mut cur = start;
    for _ in 0..m {
        out.push(cur);
        let (cx, cy, cz) = (xs[cur], ys[cur], zs[cur]);
        // Lane l sees indices ≡ l (mod 16) in increasing order and keeps its first maximum.
        let mut bv = [-1.0f32; L];
        let mut bi = [0u32; L];
        let lanes = dist[..full]
            .chunks_exact_mut(L)
            .zip(xs[..full].chunks_exact(L))
            .zip(ys[..full].chunks_exact(L))
            .zip(zs[..full].chunks_exact(L));
        for (c, (((d, x), y), z)) in lanes.enumerate() {
            let d: &mut [f32; L] = d.try_into().unwrap();
            let x: &[f32; L] = x.try_into().unwrap();
            let y: &[f32; L] = y.try_into().unwrap();
            let z: &[f32; L] = z.try_into().unwrap();
            let base = (c * L) as u32;
            for l in 0..L {
                let (dx, dy, dz) = (x[l] - cx, y[l] - cy, z[l] - cz);
                let nd = d[l].min(dx * dx + dy * dy + dz * dz);
                d[l] = nd;
                let take = nd > bv[l];
                bv[l] = if take { nd } else { bv[l] };
                bi[l] = if take { base + l as u32 } else { bi[l] };
            }
        }
        for i in full..n {
            let l = i - full;
            let (dx, dy, dz) = (xs[i] - cx, ys[i] - cy, zs[i] - cz);
            let nd = dist[i].min(dx * dx + dy * dy + dz * dz);
            dist[i] = nd;
            if nd > bv[l] {
                bv[l] = nd;
                bi[l] = i as u32;
            }
        }
        // The overall first maximum: largest value, smallest index among equals.
        let mut best = (0u32, -1.0f32);
        for l in 0..L {
            if bv[l] > best.1 || (bv[l] == best.1 && bi[l] < best.0) {
                best = (bi[l], bv[l]);
            }
        }
        cur = best.0 as usize;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    /// Same picks as the plain loop (first maximum wins), from any start, on random points with
    /// exact duplicates and a count that is not a multiple of the 8 lanes.
    #[test]
    fn lanes_pick_what_the_plain_loop_picks() {
        let mut rng = ChaCha8Rng::seed_from_u64(5);
        let mut pts: Vec<[f32; 3]> = (0..1003).map(|_| rng.gen::<[f32; 3]>()).collect();
        pts.extend_from_within(..40);
        let (xs, ys, zs): (Vec<f32>, Vec<f32>, Vec<f32>) =
            pts.iter().map(|p| (p[0], p[1], p[2])).collect();
        for start in [0, 17, 1042] {
            let (mut dist, mut got) = (Vec::new(), Vec::new());
            farthest_points_into(&xs, &ys, &zs, start, 200, &mut dist, &mut got);
            let mut d = vec![f32::INFINITY; pts.len()];
            let (mut want, mut cur) = (Vec::new(), start);
            for _ in 0..200 {
                want.push(cur);
                let mut best = (0, -1.0f32);
                for (i, q) in pts.iter().enumerate() {
                    let e = [q[0] - pts[cur][0], q[1] - pts[cur][1], q[2] - pts[cur][2]];
                    d[i] = d[i].min(e[0] * e[0] + e[1] * e[1] + e[2] * e[2]);
                    if d[i] > best.1 {
                        best = (i, d[i]);
                    }
                }
                cur = best.0;
            }
            assert_eq!(got, want, "start {start}");
        }
    }
}
