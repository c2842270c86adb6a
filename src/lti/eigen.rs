//! Eigenvalue classification: round-off parts removed, undamped modes, damping ratios (the
//! one definition the modes table, the fixed-step limits and the Bode peaks share).

use nalgebra::Complex;

/// Relative tolerance below which a part of an eigenvalue is round-off: `|Re λ| ≤ 1e-9·|λ|`
/// is an undamped (purely imaginary) eigenvalue, `|Im λ| ≤ 1e-9·|λ|` a real one.
pub const EIG_TOL: f64 = 1e-9;

/// An eigenvalue with its round-off parts set to zero: `Re λ = 0` when `|Re λ| ≤ 1e-9·|λ|`
/// (an undamped mode: c = 0 gives `Re λ ≈ ±5e-15`, which must read ζ = 0, not ζ = −5e-15), and
/// `Im λ = 0` when `|Im λ| ≤ 1e-9·|λ|`. The one test of "on the imaginary axis" used for ζ, the
/// fixed-step stability limits and unbounded Bode peaks.
pub fn clean_eigenvalue(l: Complex<f64>) -> Complex<f64> {
    let r = l.norm();
    Complex::new(
        if l.re.abs() <= EIG_TOL * r { 0.0 } else { l.re },
        if l.im.abs() <= EIG_TOL * r { 0.0 } else { l.im },
    )
}

/// True when `λ ≠ 0` lies on the imaginary axis (within [`EIG_TOL`]): an undamped mode.
pub fn is_undamped(l: Complex<f64>) -> bool {
    let l = clean_eigenvalue(l);
    l.re == 0.0 && l.im != 0.0
}

/// Damping ratio `ζ = −Re λ/|λ|` of a cleaned eigenvalue (exactly 0 for an undamped mode, 1
/// for a negative real eigenvalue as MATLAB's `damp`; 1 for λ = 0).
pub fn damping_ratio(l: Complex<f64>) -> f64 {
    let l = clean_eigenvalue(l);
    let wn = l.norm();
    if wn > 0.0 {
        -l.re / wn + 0.0 // + 0.0 turns −0 into 0
    } else {
        1.0
    }
}
