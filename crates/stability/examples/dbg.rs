use dde::{LinearDde, Matrix};
use stability::*;
fn paper_dde(kc1: f64, t1: f64) -> LinearDde {
    let (mu_s, mu_k, vs, xi, n0, sigma0, sigma1, sigma2, vb) = (
        0.3f64, 0.1f64, 0.1f64, 0.05f64, 1.0f64, 100.0f64, 10.0f64, 0.0f64, 0.18f64,
    );
    let e = (-(vb / vs) * (vb / vs)).exp();
    let g = mu_k + (mu_s - mu_k) * e;
    let dg = -2.0 * vb / (vs * vs) * (mu_s - mu_k) * e;
    let b0 = g + sigma2 * vb;
    let a0 = sigma0 * vb / g;
    let c = vb * dg / g;
    let l = Matrix::from_rows(&[
        &[0.0, 1.0, 0.0],
        &[
            -1.0 - kc1 * b0,
            -2.0 * xi - n0 * (sigma1 * c + sigma2),
            n0 * (sigma0 - sigma1 * a0),
        ],
        &[0.0, -c, -a0],
    ]);
    let mut r = Matrix::zeros(3);
    r.set(1, 0, kc1 * b0);
    LinearDde::new(l, vec![(t1, r)]).unwrap()
}
fn main() {
    let t1: f64 = std::env::args()
        .nth(1)
        .map(|s| s.parse().unwrap())
        .unwrap_or(0.75);
    let dde = paper_dde(2.0, t1);
    for n in [4usize, 6, 8, 12, 18] {
        for roots in [1usize, 2, 3] {
            let o = Options {
                nodes: Some(n),
                roots,
                ..Options::default()
            };
            let sp = rightmost_roots(&dde, &o).unwrap();
            let od = Options {
                fast: false,
                ..o.clone()
            };
            let sd = rightmost_roots(&dde, &od).unwrap();
            let same = sp.roots.len() == sd.roots.len()
                && sp
                    .roots
                    .iter()
                    .zip(&sd.roots)
                    .all(|(a, b)| (a.value - b.value).norm() < 1e-10)
                && sp.spurious == sd.spurious
                && sp.n_unstable == sd.n_unstable;
            println!(
                "N {n} roots {roots}: dense {} same {same} spurious {} {}  {:?}",
                sp.dense_solves,
                sp.spurious,
                sd.spurious,
                sp.roots.iter().map(|r| r.value).collect::<Vec<_>>()
            );
        }
    }
}
