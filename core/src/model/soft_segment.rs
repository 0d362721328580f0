//! The constant-curvature map of one planar soft segment (Della Santina et al., IJRR 2020).
//!
//! A planar, inextensible segment of length `L` bent to the curvature angle `q` (the angle
//! between its base and tip tangents; radius `L / q`) has its tip at
//! `(L sin q / q, L (1 - cos q) / q)` and its chord (base to tip) at angle `q / 2` with
//! length `2 L sin(q/2) / q`. The dynamically consistent augmented rigid robot is the RPPR
//! chain `xi = [q/2, h(q), h(q), q/2]` with `h(q) = L sin(q/2) / q`, half the chord: the first
//! prismatic joint ends at the chord's midpoint (where the segment's mass is lumped) and the
//! second at the tip, where the last revolute joint turns the frame to the tip tangent.
//!
//! `h` and its first two derivatives are evaluated by their Taylor series near `q = 0`
//! (where the closed forms are 0/0), so the map is smooth, and exact to rounding, through the
//! straight configuration.

/// Below this |q| the Taylor series is used. At 0.1 rad the first omitted series term is
/// below 1e-17 L, and above it the closed forms lose at most ~1e-13 L to cancellation.
const SERIES_BELOW: f64 = 0.1;

/// Half chord `h(q) = L sin(q/2) / q` and its derivatives `h'(q)`, `h''(q)`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct HalfChord {
    pub h: f64,
    pub dh: f64,
    pub ddh: f64,
}

/// Half-chord length of a segment of length `length` at curvature angle `q` (rad), with
/// its first and second derivatives with respect to `q`.
pub fn half_chord(length: f64, q: f64) -> HalfChord {
    // h(q) = (L/2) sinc(q/2); write x = q/2 and sinc(x) = sin(x)/x.
    if q.abs() < SERIES_BELOW {
        // sinc(x) = 1 - x^2/6 + x^4/120 - x^6/5040 + x^8/362880
        let x = 0.5 * q;
        let x2 = x * x;
        let sinc = 1.0 - x2 / 6.0 * (1.0 - x2 / 20.0 * (1.0 - x2 / 42.0 * (1.0 - x2 / 72.0)));
        // d sinc/dx = -x/3 + x^3/30 - x^5/840 + x^7/45360
        let dsinc = -x / 3.0 * (1.0 - x2 / 10.0 * (1.0 - x2 / 28.0 * (1.0 - x2 / 54.0)));
        // d2 sinc/dx2 = -1/3 + x^2/10 - x^4/168 + x^6/6480
        let ddsinc = -1.0 / 3.0 + x2 / 10.0 - x2 * x2 / 168.0 + x2 * x2 * x2 / 6480.0;
        // h = (L/2) sinc(x), dh/dq = (L/4) sinc'(x), d2h/dq2 = (L/8) sinc''(x).
        HalfChord {
            h: 0.5 * length * sinc,
            dh: 0.25 * length * dsinc,
            ddh: 0.125 * length * ddsinc,
        }
    } else {
        let (s, c) = (0.5 * q).sin_cos();
        let q2 = q * q;
        let h = length * s / q;
        let dh = length * (0.5 * q * c - s) / q2;
        // d/dq [(q c/2 - s) / q^2] = (-q^2 s / 4 - q c + 2 s) / q^3
        let ddh = length * (-0.25 * q2 * s - q * c + 2.0 * s) / (q2 * q);
        HalfChord { h, dh, ddh }
    }
}

/// Tip position of the segment in its base frame (closed form of the PCC kinematics).
pub fn tip_position(length: f64, q: f64) -> [f64; 2] {
    let hc = half_chord(length, q);
    let (s, c) = (0.5 * q).sin_cos();
    // Chord of length 2h at angle q/2.
    [2.0 * hc.h * c, 2.0 * hc.h * s]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn series_and_closed_form_agree_at_the_switch() {
        let l = 0.7;
        let below = half_chord(l, SERIES_BELOW * (1.0 - 1e-12));
        let above = half_chord(l, SERIES_BELOW * (1.0 + 1e-12));
        assert!((below.h - above.h).abs() < 1e-13);
        assert!((below.dh - above.dh).abs() < 1e-12);
        assert!((below.ddh - above.ddh).abs() < 1e-10);
    }

    #[test]
    fn straight_segment() {
        let hc = half_chord(2.0, 0.0);
        assert_eq!(hc.h, 1.0);
        assert_eq!(hc.dh, 0.0);
        assert!((hc.ddh - (-2.0 / 24.0)).abs() < 1e-15);
        assert_eq!(tip_position(2.0, 0.0), [2.0, 0.0]);
    }

    #[test]
    fn half_circle_tip() {
        // q = pi: a half circle of radius L/pi ends at (0, 2L/pi).
        let [x, y] = tip_position(1.0, std::f64::consts::PI);
        assert!(x.abs() < 1e-15);
        assert!((y - 2.0 / std::f64::consts::PI).abs() < 1e-15);
    }
}
