//! Temperature-dependent material properties.
//!
//! A [`Property`] is a function of the temperature made of pieces, each linear in T, as the
//! rows of the paper's Tables 3 and 4 are printed ("1.260 + 0.016 T for T < 1268 K",
//! "4420 - 500 (T - T_s*) / dT in the mushy band"). A piece holds from its start to the start
//! of the next one, so a property may jump where two pieces meet: Table 3's conductivity and
//! heat capacity jump at 1268 K and at the band's edges, and the jumps are kept as printed,
//! not smoothed. Conduction takes a jump of k in its stride (the harmonic mean of Eq. 40 keeps
//! the flux continuous), and a jump of c_p is integrated exactly by the enthalpy
//! ([`crate::thermal::EnthalpyCurve`]), so no smoothing width is needed.
//!
//! A property is defined over a temperature domain [T_lo, T_hi]; outside it the property holds
//! its value at the nearer end (the material's stated range of validity: a linear row of a
//! table is not extrapolated to temperatures it was not measured at).

use serde::{Deserialize, Serialize};
use std::fmt;

/// One piece of a [`Property`]: value = a + b (T - t0) from `from` up to the next piece.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Piece {
    /// Temperature at which the piece starts (K).
    pub from: f64,
    /// Value at `t0` (the property's unit).
    pub a: f64,
    /// Slope (the property's unit per K).
    pub b: f64,
    /// Reference temperature of the linear form (K): 0 for rows printed as a + b T, T_s* for
    /// the mushy ramps printed as a + c (T - T_s*) / dT.
    pub t0: f64,
}

impl Piece {
    /// The value at `t` (K).
    #[inline]
    pub fn at(&self, t: f64) -> f64 {
        self.a + self.b * (t - self.t0)
    }
}

/// A temperature-dependent material property (see the module doc).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Property {
    /// Pieces in ascending order of `from`; the first one's `from` is the lower end of the
    /// domain.
    pieces: Vec<Piece>,
    /// Upper end of the domain (K).
    upper: f64,
}

/// Why a property cannot be built.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct PropertyError(pub String);

impl fmt::Display for PropertyError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for PropertyError {}

impl Property {
    /// The same value at every temperature.
    pub fn constant(value: f64) -> Self {
        Self {
            pieces: vec![Piece {
                from: 0.0,
                a: value,
                b: 0.0,
                t0: 0.0,
            }],
            upper: 0.0,
        }
    }

    /// Linear between `nodes` (T in K, strictly ascending; finite values), constant outside:
    /// a continuous property.
    pub fn piecewise(nodes: Vec<(f64, f64)>) -> Result<Self, String> {
        if nodes.is_empty() {
            return Err("a piecewise property needs at least one (T, value) node".into());
        }
        if nodes.iter().any(|(t, v)| !(t.is_finite() && v.is_finite())) {
            return Err(format!("property nodes {nodes:?} must be finite"));
        }
        if nodes.windows(2).any(|w| !(w[1].0 > w[0].0)) {
            return Err(format!(
                "property nodes {nodes:?} must have strictly ascending temperatures"
            ));
        }
        if nodes.len() == 1 {
            return Ok(Self::constant(nodes[0].1));
        }
        let pieces = nodes
            .windows(2)
            .map(|w| Piece {
                from: w[0].0,
                a: w[0].1,
                b: (w[1].1 - w[0].1) / (w[1].0 - w[0].0),
                t0: w[0].0,
            })
            .collect();
        Ok(Self {
            pieces,
            upper: nodes[nodes.len() - 1].0,
        })
    }

    /// Pieces that may jump where they meet, over the domain [`pieces[0].from`, `upper`].
    /// The starts must be finite and strictly ascending and below `upper`, the coefficients
    /// finite.
    pub fn from_pieces(pieces: Vec<Piece>, upper: f64) -> Result<Self, PropertyError> {
        if pieces.is_empty() {
            return Err(PropertyError("a property needs at least one piece".into()));
        }
        for (k, p) in pieces.iter().enumerate() {
            if !(p.from.is_finite() && p.a.is_finite() && p.b.is_finite() && p.t0.is_finite()) {
                return Err(PropertyError(format!(
                    "piece {k} has a non-finite start or coefficient"
                )));
            }
        }
        if let Some(k) = pieces.windows(2).position(|w| !(w[1].from > w[0].from)) {
            return Err(PropertyError(format!(
                "piece {} starts at {} K, not above the start {} K of piece {k}: temperatures \
                 must be strictly ascending",
                k + 1,
                pieces[k + 1].from,
                pieces[k].from
            )));
        }
        let last = pieces[pieces.len() - 1].from;
        if !(upper.is_finite() && (upper > last || (pieces.len() == 1 && upper >= last))) {
            return Err(PropertyError(format!(
                "the domain's upper end {upper} K must be finite and above the last piece's \
                 start {last} K"
            )));
        }
        Ok(Self { pieces, upper })
    }

    /// The pieces.
    pub fn pieces(&self) -> &[Piece] {
        &self.pieces
    }

    /// The domain [T_lo, T_hi] (K) outside which the property holds its end values.
    pub fn domain(&self) -> (f64, f64) {
        (self.pieces[0].from, self.upper)
    }

    /// The index of the piece that holds `t` (already inside the domain).
    #[inline]
    fn piece_index(&self, t: f64) -> usize {
        // Few pieces: a linear scan.
        let n = self.pieces.len();
        let mut k = 0;
        while k + 1 < n && self.pieces[k + 1].from <= t {
            k += 1;
        }
        k
    }

    /// The value at temperature `t` (K).
    #[inline]
    pub fn at(&self, t: f64) -> f64 {
        if self.pieces.len() == 1 && self.pieces[0].b == 0.0 {
            return self.pieces[0].a;
        }
        let t = t.clamp(self.pieces[0].from, self.upper);
        self.pieces[self.piece_index(t)].at(t)
    }

    /// Whether the property has one value at every temperature.
    pub fn is_constant(&self) -> bool {
        self.pieces
            .iter()
            .all(|p| p.b == 0.0 && p.a == self.pieces[0].a)
    }

    /// The smallest and the largest value over the domain (at the ends of the pieces, the
    /// function being linear on each; a jump's one-sided limit counts).
    pub fn range(&self) -> (f64, f64) {
        let mut lo = f64::INFINITY;
        let mut hi = f64::NEG_INFINITY;
        for (k, p) in self.pieces.iter().enumerate() {
            let end = self.pieces.get(k + 1).map_or(self.upper, |q| q.from);
            for v in [p.at(p.from), p.at(end)] {
                lo = lo.min(v);
                hi = hi.max(v);
            }
        }
        (lo, hi)
    }

    /// The ends (from, to) of each piece inside the domain (K).
    pub fn intervals(&self) -> impl Iterator<Item = (Piece, f64, f64)> + '_ {
        self.pieces.iter().enumerate().map(|(k, p)| {
            let end = self.pieces.get(k + 1).map_or(self.upper, |q| q.from);
            (*p, p.from, end)
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn piece(from: f64, a: f64, b: f64, t0: f64) -> Piece {
        Piece { from, a, b, t0 }
    }

    #[test]
    fn pieces_evaluate_as_printed_and_may_jump() {
        // Table 3's conductivity: 1.260 + 0.016 T below 1268 K, 3.513 + 0.013 T to T_m.
        let k = Property::from_pieces(
            vec![
                piece(300.0, 1.26, 0.016, 0.0),
                piece(1268.0, 3.513, 0.013, 0.0),
                piece(1923.0, -12.752, 0.024, 0.0),
            ],
            5000.0,
        )
        .unwrap();
        assert!((k.at(1000.0) - 17.26).abs() < 1e-12);
        // The jump at 1268 K: the upper piece holds from its start.
        assert!((k.at(1267.999999) - (1.26 + 0.016 * 1267.999999)).abs() < 1e-12);
        assert!((k.at(1268.0) - (3.513 + 0.013 * 1268.0)).abs() < 1e-12);
        // Outside the domain the end values hold.
        assert_eq!(k.at(100.0), k.at(300.0));
        assert_eq!(k.at(9000.0), k.at(5000.0));
        // The range includes a jump's one-sided limits.
        let (lo, hi) = k.range();
        assert!((lo - 6.06).abs() < 1e-12 && (hi - 107.248).abs() < 1e-9);
        // A ramp printed as a + c (T - T_s*) / dT.
        let rho = Property::from_pieces(
            vec![
                piece(300.0, 4420.0, 0.0, 0.0),
                piece(1823.0, 4420.0, -500.0 / 200.0, 1823.0),
                piece(2023.0, 3920.0, 0.0, 0.0),
            ],
            5000.0,
        )
        .unwrap();
        assert_eq!(rho.at(1923.0), 4170.0);
    }

    #[test]
    fn bad_pieces_are_refused() {
        let p = |from| piece(from, 1.0, 0.0, 0.0);
        assert!(Property::from_pieces(vec![], 10.0).is_err());
        assert!(Property::from_pieces(vec![p(300.0), p(300.0)], 1000.0).is_err());
        assert!(Property::from_pieces(vec![p(300.0), p(200.0)], 1000.0).is_err());
        assert!(Property::from_pieces(vec![p(300.0)], 200.0).is_err());
        assert!(Property::from_pieces(vec![p(f64::NAN)], 200.0).is_err());
    }

    #[test]
    fn nodes_interpolate_and_hold_outside() {
        let k = Property::piecewise(vec![(300.0, 10.0), (1300.0, 30.0)]).unwrap();
        assert_eq!(k.at(0.0), 10.0);
        assert_eq!(k.at(800.0), 20.0);
        assert_eq!(k.at(5000.0), 30.0);
        assert_eq!(k.range(), (10.0, 30.0));
        assert!(Property::constant(3.0).is_constant() && !k.is_constant());
        assert_eq!(Property::constant(3.0).at(f64::MAX), 3.0);
    }
}
