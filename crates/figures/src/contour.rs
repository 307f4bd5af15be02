//! The zero contour of a gridded field by marching squares (linear interpolation on cell
//! edges; saddle cells resolved by the cell-centre average).

/// Line segments of `{v = 0}` for `values[j * xs.len() + i]` at `(xs[i], ys[j])`.
/// Cells with a non-finite corner are skipped.
pub fn zero_contour(xs: &[f64], ys: &[f64], values: &[f64]) -> Vec<((f64, f64), (f64, f64))> {
    let (nx, ny) = (xs.len(), ys.len());
    let mut segs = Vec::new();
    if nx < 2 || ny < 2 || values.len() != nx * ny {
        return segs;
    }
    let v = |i: usize, j: usize| values[j * nx + i];
    // crossing point on the edge between corners a and b (values fa, fb of opposite sign)
    let cross = |pa: (f64, f64), fa: f64, pb: (f64, f64), fb: f64| {
        let t = fa / (fa - fb);
        (pa.0 + t * (pb.0 - pa.0), pa.1 + t * (pb.1 - pa.1))
    };
    for j in 0..ny - 1 {
        for i in 0..nx - 1 {
            // corners counter-clockwise: 0 (i,j), 1 (i+1,j), 2 (i+1,j+1), 3 (i,j+1)
            let p = [
                (xs[i], ys[j]),
                (xs[i + 1], ys[j]),
                (xs[i + 1], ys[j + 1]),
                (xs[i], ys[j + 1]),
            ];
            let f = [v(i, j), v(i + 1, j), v(i + 1, j + 1), v(i, j + 1)];
            if f.iter().any(|x| !x.is_finite()) {
                continue;
            }
            let pos = f.map(|x| x > 0.0);
            let mut pts = Vec::with_capacity(4);
            for e in 0..4 {
                let (a, b) = (e, (e + 1) % 4);
                if pos[a] != pos[b] {
                    pts.push((e, cross(p[a], f[a], p[b], f[b])));
                }
            }
            match pts.len() {
                2 => segs.push((pts[0].1, pts[1].1)),
                4 => {
                    // saddle: connect according to the sign at the centre
                    let centre = f.iter().sum::<f64>() / 4.0;
                    if (centre > 0.0) == pos[0] {
                        segs.push((pts[0].1, pts[3].1));
                        segs.push((pts[1].1, pts[2].1));
                    } else {
                        segs.push((pts[0].1, pts[1].1));
                        segs.push((pts[2].1, pts[3].1));
                    }
                }
                _ => {}
            }
        }
    }
    segs
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn circle_contour_lies_on_the_circle() {
        let n = 41;
        let xs: Vec<f64> = (0..n)
            .map(|i| -1.5 + 3.0 * i as f64 / (n - 1) as f64)
            .collect();
        let ys = xs.clone();
        let values: Vec<f64> = ys
            .iter()
            .flat_map(|&y| xs.iter().map(move |&x| x * x + y * y - 1.0))
            .collect();
        let segs = zero_contour(&xs, &ys, &values);
        assert!(segs.len() > 50);
        let h = 3.0 / (n - 1) as f64;
        for (a, b) in segs {
            for p in [a, b] {
                let r = (p.0 * p.0 + p.1 * p.1).sqrt();
                // linear interpolation of a quadratic: error O(h²)
                assert!((r - 1.0).abs() < h * h, "r = {r}");
            }
        }
    }

    #[test]
    fn no_sign_change_no_contour() {
        let xs = [0.0, 1.0, 2.0];
        let segs = zero_contour(&xs, &xs, &[1.0; 9]);
        assert!(segs.is_empty());
        let mut v = [1.0; 9];
        v[4] = f64::NAN;
        assert!(zero_contour(&xs, &xs, &v).is_empty());
    }
}
