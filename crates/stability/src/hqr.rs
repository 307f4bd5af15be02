//! Eigenvalues of a small dense real matrix: balancing, Hessenberg reduction by stabilised
//! elementary similarity transforms and the Francis double-shift QR iteration (EISPACK
//! `balanc`/`elmhes`/`hqr`, as in Press et al., *Numerical Recipes*, 2nd ed., §11.5–11.6).
//!
//! For the generators of this crate (a few dozen rows) faer's general-purpose dense solver
//! spends most of its time in set-up (≈ 30 µs at n = 11, 100 µs at n = 21, measured in
//! `docs/perf/stability.md`), while this textbook `O(10 n³)` iteration takes a few
//! microseconds. Larger matrices go to faer ([`crate::Eigensolver`]). The two agree to
//! rounding (`tests/eigensolver.rs`); accuracy beyond that comes from Newton refinement anyway.

/// Eigenvalues of the row-major `n × n` matrix `a` (destroyed) into `wr`, `wi`.
/// `Err(())` if the QR iteration needs more than 60 iterations for one eigenvalue.
pub(crate) fn eigenvalues(
    n: usize,
    a: &mut [f64],
    wr: &mut [f64],
    wi: &mut [f64],
) -> Result<(), ()> {
    if n == 0 {
        return Ok(());
    }
    balance(n, a);
    hessenberg(n, a);
    hqr(n, a, wr, wi)
}

/// 1-based access helper.
macro_rules! at {
    ($a:ident, $n:ident, $i:expr, $j:expr) => {
        $a[($i - 1) * $n + ($j - 1)]
    };
}

fn balance(n: usize, a: &mut [f64]) {
    const RADIX: f64 = 2.0;
    let sqrdx = RADIX * RADIX;
    let mut done = false;
    let mut sweeps = 0;
    while !done && sweeps < 100 {
        done = true;
        sweeps += 1;
        for i in 1..=n {
            let (mut r, mut c) = (0.0, 0.0);
            for j in 1..=n {
                if j != i {
                    c += at!(a, n, j, i).abs();
                    r += at!(a, n, i, j).abs();
                }
            }
            if c != 0.0 && r != 0.0 {
                let mut g = r / RADIX;
                let mut f = 1.0;
                let s = c + r;
                while c < g {
                    f *= RADIX;
                    c *= sqrdx;
                }
                g = r * RADIX;
                while c > g {
                    f /= RADIX;
                    c /= sqrdx;
                }
                if (c + r) / f < 0.95 * s {
                    done = false;
                    let g = 1.0 / f;
                    for j in 1..=n {
                        at!(a, n, i, j) *= g;
                    }
                    for j in 1..=n {
                        at!(a, n, j, i) *= f;
                    }
                }
            }
        }
    }
}

fn hessenberg(n: usize, a: &mut [f64]) {
    for m in 2..n {
        let mut x = 0.0f64;
        let mut i = m;
        for j in m..=n {
            if at!(a, n, j, m - 1).abs() > x.abs() {
                x = at!(a, n, j, m - 1);
                i = j;
            }
        }
        if i != m {
            for j in (m - 1)..=n {
                a.swap((i - 1) * n + (j - 1), (m - 1) * n + (j - 1));
            }
            for j in 1..=n {
                a.swap((j - 1) * n + (i - 1), (j - 1) * n + (m - 1));
            }
        }
        if x != 0.0 {
            for i in (m + 1)..=n {
                let mut y = at!(a, n, i, m - 1);
                if y != 0.0 {
                    y /= x;
                    at!(a, n, i, m - 1) = 0.0;
                    for j in m..=n {
                        let amj = at!(a, n, m, j);
                        at!(a, n, i, j) -= y * amj;
                    }
                    for j in 1..=n {
                        let aji = at!(a, n, j, i);
                        at!(a, n, j, m) += y * aji;
                    }
                }
            }
        }
    }
}

#[allow(clippy::many_single_char_names)]
fn hqr(n: usize, a: &mut [f64], wr: &mut [f64], wi: &mut [f64]) -> Result<(), ()> {
    let sign = |a: f64, b: f64| if b >= 0.0 { a.abs() } else { -a.abs() };
    let mut anorm = 0.0;
    for i in 1..=n {
        for j in i.saturating_sub(1).max(1)..=n {
            anorm += at!(a, n, i, j).abs();
        }
    }
    let mut nn = n;
    let mut t = 0.0;
    let (mut p, mut q, mut r, mut s, mut w, mut x, mut y, mut z): (
        f64,
        f64,
        f64,
        f64,
        f64,
        f64,
        f64,
        f64,
    );
    while nn >= 1 {
        let mut its = 0;
        loop {
            let mut l = nn;
            while l >= 2 {
                s = at!(a, n, l - 1, l - 1).abs() + at!(a, n, l, l).abs();
                if s == 0.0 {
                    s = anorm;
                }
                if at!(a, n, l, l - 1).abs() + s == s {
                    at!(a, n, l, l - 1) = 0.0;
                    break;
                }
                l -= 1;
            }
            x = at!(a, n, nn, nn);
            if l == nn {
                wr[nn - 1] = x + t;
                wi[nn - 1] = 0.0;
                nn -= 1;
            } else {
                y = at!(a, n, nn - 1, nn - 1);
                w = at!(a, n, nn, nn - 1) * at!(a, n, nn - 1, nn);
                if l == nn - 1 {
                    p = 0.5 * (y - x);
                    q = p * p + w;
                    z = q.abs().sqrt();
                    x += t;
                    if q >= 0.0 {
                        z = p + sign(z, p);
                        wr[nn - 2] = x + z;
                        wr[nn - 1] = x + z;
                        if z != 0.0 {
                            wr[nn - 1] = x - w / z;
                        }
                        wi[nn - 2] = 0.0;
                        wi[nn - 1] = 0.0;
                    } else {
                        wr[nn - 2] = x + p;
                        wr[nn - 1] = x + p;
                        wi[nn - 2] = -z;
                        wi[nn - 1] = z;
                    }
                    nn = nn.saturating_sub(2);
                } else {
                    if its == 60 {
                        return Err(());
                    }
                    if its % 10 == 0 && its > 0 {
                        // exceptional shift
                        t += x;
                        for i in 1..=nn {
                            at!(a, n, i, i) -= x;
                        }
                        s = at!(a, n, nn, nn - 1).abs() + at!(a, n, nn - 1, nn - 2).abs();
                        x = 0.75 * s;
                        y = x;
                        w = -0.4375 * s * s;
                    }
                    its += 1;
                    let mut m = nn - 2;
                    loop {
                        z = at!(a, n, m, m);
                        r = x - z;
                        s = y - z;
                        p = (r * s - w) / at!(a, n, m + 1, m) + at!(a, n, m, m + 1);
                        q = at!(a, n, m + 1, m + 1) - z - r - s;
                        r = at!(a, n, m + 2, m + 1);
                        s = p.abs() + q.abs() + r.abs();
                        p /= s;
                        q /= s;
                        r /= s;
                        if m == l {
                            break;
                        }
                        let u = at!(a, n, m, m - 1).abs() * (q.abs() + r.abs());
                        let v = p.abs()
                            * (at!(a, n, m - 1, m - 1).abs()
                                + z.abs()
                                + at!(a, n, m + 1, m + 1).abs());
                        if u + v == v {
                            break;
                        }
                        m -= 1;
                    }
                    for i in (m + 2)..=nn {
                        at!(a, n, i, i - 2) = 0.0;
                        if i != m + 2 {
                            at!(a, n, i, i - 3) = 0.0;
                        }
                    }
                    let mut k = m;
                    while k < nn {
                        if k != m {
                            p = at!(a, n, k, k - 1);
                            q = at!(a, n, k + 1, k - 1);
                            r = 0.0;
                            if k != nn - 1 {
                                r = at!(a, n, k + 2, k - 1);
                            }
                            x = p.abs() + q.abs() + r.abs();
                            if x != 0.0 {
                                p /= x;
                                q /= x;
                                r /= x;
                            }
                        }
                        s = sign((p * p + q * q + r * r).sqrt(), p);
                        if s != 0.0 {
                            if k == m {
                                if l != m {
                                    at!(a, n, k, k - 1) = -at!(a, n, k, k - 1);
                                }
                            } else {
                                at!(a, n, k, k - 1) = -s * x;
                            }
                            p += s;
                            x = p / s;
                            y = q / s;
                            z = r / s;
                            q /= p;
                            r /= p;
                            for j in k..=nn {
                                p = at!(a, n, k, j) + q * at!(a, n, k + 1, j);
                                if k != nn - 1 {
                                    p += r * at!(a, n, k + 2, j);
                                    at!(a, n, k + 2, j) -= p * z;
                                }
                                at!(a, n, k + 1, j) -= p * y;
                                at!(a, n, k, j) -= p * x;
                            }
                            let mmin = if nn < k + 3 { nn } else { k + 3 };
                            for i in l..=mmin {
                                p = x * at!(a, n, i, k) + y * at!(a, n, i, k + 1);
                                if k != nn - 1 {
                                    p += z * at!(a, n, i, k + 2);
                                    at!(a, n, i, k + 2) -= p * r;
                                }
                                at!(a, n, i, k + 1) -= p * q;
                                at!(a, n, i, k) -= p;
                            }
                        }
                        k += 1;
                    }
                }
            }
            if nn < 2 || l >= nn - 1 {
                break;
            }
        }
    }
    Ok(())
}
