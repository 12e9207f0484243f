//! PNG plots in one style (plotters, bitmap backend, an embedded DejaVu Sans font: no system
//! font or C library is needed).
//!
//! [`LineChart`] draws curves and markers (linear or log axes); [`ParticleMap`] draws
//! particles coloured by a field with a colour bar. Colours are fixed per scheme name so
//! the same method has the same colour in every plot.

use anyhow::{Context, anyhow};
use plotters::coord::combinators::BindKeyPoints;
use plotters::coord::ranged1d::{AsRangedCoord, ValueFormatter};
use plotters::prelude::*;
use std::path::Path;
use std::sync::Once;

/// Width and height of every chart (px).
pub const SIZE: (u32, u32) = (1100, 750);
const FONT: &str = "sans-serif";

/// The font size for a caption `text` on `area`: `size`, or the largest smaller size at which
/// the text fits the area's width less its two `margin`s. plotters centres a caption and clips
/// what overflows, which cut the first letters off the long titles of the melt-track maps.
fn caption_size<DB: DrawingBackend>(
    area: &DrawingArea<DB, plotters::coord::Shift>,
    text: &str,
    size: u32,
    margin: u32,
) -> u32 {
    let width = area.dim_in_pixel().0.saturating_sub(2 * margin);
    let mut s = size;
    while s > 12 {
        match area.estimate_text_size(text, &(FONT, s).into_text_style(area)) {
            Ok((w, _)) if w > width => s -= 1,
            _ => break,
        }
    }
    s
}
static FONT_INIT: Once = Once::new();

fn init_font() {
    FONT_INIT.call_once(|| {
        plotters::style::register_font(
            FONT,
            FontStyle::Normal,
            include_bytes!("../assets/DejaVuSans.ttf"),
        )
        .map_err(|_| ())
        .expect("the embedded font parses");
    });
}

/// How a series is drawn.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Mark {
    /// A line through the points.
    Line,
    /// A dashed line (references, analytic solutions).
    Dashed,
    /// Filled circles.
    Dots,
    /// Hollow circles (experimental data).
    Circles,
    /// Hollow triangles (a second experiment).
    Triangles,
    /// Line and dots.
    LineDots,
}

/// One series of a chart.
#[derive(Clone, Debug)]
pub struct Series {
    /// Legend label.
    pub label: String,
    /// Points (x, y).
    pub points: Vec<(f64, f64)>,
    /// Drawing style.
    pub mark: Mark,
    /// Colour.
    pub color: RGBColor,
    /// Text drawn beside each point (empty, or one per point).
    pub labels: Vec<String>,
}

impl Series {
    /// A series with the colour of its label (see [`color_for`]).
    pub fn new(label: impl Into<String>, points: Vec<(f64, f64)>, mark: Mark) -> Self {
        let label = label.into();
        let color = color_for(&label);
        Self {
            label,
            points,
            mark,
            color,
            labels: Vec::new(),
        }
    }
    /// The same series with a text beside each point (e.g. the resolution of each run).
    pub fn point_labels(mut self, labels: Vec<String>) -> Self {
        debug_assert_eq!(labels.len(), self.points.len());
        self.labels = labels;
        self
    }
    /// The same series in another colour.
    pub fn color(mut self, c: RGBColor) -> Self {
        self.color = c;
        self
    }
}

/// Where the legend goes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Legend {
    /// The corner where the legend covers the fewest data points (upper left, upper right,
    /// lower right, lower left on a tie).
    Auto,
    /// Upper left corner.
    UpperLeft,
    /// Upper right corner.
    UpperRight,
    /// Lower left corner.
    LowerLeft,
    /// Lower right corner.
    LowerRight,
}

/// A chart of curves and markers.
#[derive(Clone, Debug)]
pub struct LineChart {
    /// Title.
    pub title: String,
    /// x-axis label with unit.
    pub x_label: String,
    /// y-axis label with unit.
    pub y_label: String,
    /// Logarithmic x axis.
    pub x_log: bool,
    /// Logarithmic y axis.
    pub y_log: bool,
    /// x range; `None` fits the data.
    pub x_range: Option<(f64, f64)>,
    /// y range; `None` fits the data.
    pub y_range: Option<(f64, f64)>,
    /// Legend position.
    pub legend: Legend,
    /// The series.
    pub series: Vec<Series>,
}

impl LineChart {
    /// An empty chart with labelled axes.
    pub fn new(
        title: impl Into<String>,
        x_label: impl Into<String>,
        y_label: impl Into<String>,
    ) -> Self {
        Self {
            title: title.into(),
            x_label: x_label.into(),
            y_label: y_label.into(),
            x_log: false,
            y_log: false,
            x_range: None,
            y_range: None,
            legend: Legend::Auto,
            series: Vec::new(),
        }
    }

    /// Adds a series.
    pub fn add(&mut self, s: Series) -> &mut Self {
        self.series.push(s);
        self
    }

    fn data_range(&self, pick: impl Fn(&(f64, f64)) -> f64, log: bool) -> (f64, f64) {
        let vals = self
            .series
            .iter()
            .flat_map(|s| s.points.iter().map(&pick))
            .filter(|v| v.is_finite() && (!log || *v > 0.0));
        let (lo, hi) = vals.fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
            (a.min(v), b.max(v))
        });
        if !lo.is_finite() {
            return if log { (0.1, 10.0) } else { (0.0, 1.0) };
        }
        if log {
            let (l, h) = (lo.log10(), hi.log10());
            let pad = ((h - l) * 0.08).max(0.05);
            (10f64.powf(l - pad), 10f64.powf(h + pad))
        } else {
            let span = if hi > lo {
                hi - lo
            } else {
                lo.abs().max(1e-12)
            };
            (lo - 0.05 * span, hi + 0.05 * span)
        }
    }

    /// Draws the chart into a PNG file.
    pub fn save(&self, path: &Path) -> anyhow::Result<()> {
        init_font();
        let x = self
            .x_range
            .unwrap_or_else(|| self.data_range(|p| p.0, self.x_log));
        let y = self
            .y_range
            .unwrap_or_else(|| self.data_range(|p| p.1, self.y_log));
        let legend = match self.legend {
            Legend::Auto => self.emptiest_corner(x, y),
            l => l,
        };
        // Log axes get their own ticks: plotters labels only powers of ten, which leaves a
        // range of less than a decade without a single label.
        let log_axis = |(lo, hi): (f64, f64)| {
            let (major, minor) = log_ticks(lo, hi);
            (lo..hi)
                .log_scale()
                .with_key_points(major)
                .with_light_points(minor)
        };
        // Point labels go up and to the right, or to the left near the right edge.
        let offsets: Vec<Vec<(i32, i32)>> = self
            .series
            .iter()
            .map(|s| {
                s.points
                    .iter()
                    .zip(&s.labels)
                    .map(|(p, l)| {
                        let f = if self.x_log {
                            (p.0.log10() - x.0.log10()) / (x.1.log10() - x.0.log10())
                        } else {
                            (p.0 - x.0) / (x.1 - x.0)
                        };
                        if f > 0.82 {
                            (-9 - 9 * l.chars().count() as i32, 8)
                        } else {
                            (9, -24)
                        }
                    })
                    .collect()
            })
            .collect();
        // Linear axes: tick values within round-off of zero are labelled 0.
        let snap = (
            if self.x_log { 0.0 } else { x.1 - x.0 },
            if self.y_log { 0.0 } else { y.1 - y.0 },
        );
        let r = match (self.x_log, self.y_log) {
            (false, false) => self.draw(path, x.0..x.1, y.0..y.1, legend, &offsets, snap),
            (true, false) => self.draw(path, log_axis(x), y.0..y.1, legend, &offsets, snap),
            (false, true) => self.draw(path, x.0..x.1, log_axis(y), legend, &offsets, snap),
            (true, true) => self.draw(path, log_axis(x), log_axis(y), legend, &offsets, snap),
        };
        r.with_context(|| format!("drawing {}", path.display()))
    }

    /// The corner of the plot area whose legend box holds the fewest data points (points
    /// and samples along the lines, in the axes' own linear or log scale).
    pub fn emptiest_corner(&self, x: (f64, f64), y: (f64, f64)) -> Legend {
        let norm = |v: f64, (lo, hi): (f64, f64), log: bool| {
            if log {
                (v.log10() - lo.log10()) / (hi.log10() - lo.log10())
            } else {
                (v - lo) / (hi - lo)
            }
        };
        // The legend box as a fraction of the plot area (about 960 x 600 px): 26 px a line,
        // 11 px a character.
        let chars = self
            .series
            .iter()
            .map(|s| s.label.chars().count())
            .max()
            .unwrap_or(0);
        let w = (64.0 + 11.0 * chars as f64) / 960.0;
        let h = (24.0 + 26.0 * self.series.len() as f64) / 600.0;
        let mut samples = Vec::new();
        for s in &self.series {
            let pts: Vec<(f64, f64)> = s
                .points
                .iter()
                .filter(|p| p.0.is_finite() && p.1.is_finite())
                .filter(|p| (!self.x_log || p.0 > 0.0) && (!self.y_log || p.1 > 0.0))
                .map(|p| (norm(p.0, x, self.x_log), norm(p.1, y, self.y_log)))
                .collect();
            samples.extend(pts.iter().copied());
            if matches!(s.mark, Mark::Line | Mark::LineDots | Mark::Dashed) {
                for seg in pts.windows(2) {
                    for k in 1..10 {
                        let f = k as f64 / 10.0;
                        samples.push((
                            seg[0].0 + f * (seg[1].0 - seg[0].0),
                            seg[0].1 + f * (seg[1].1 - seg[0].1),
                        ));
                    }
                }
            }
        }
        let corners = [
            (Legend::UpperLeft, (0.0, w), (1.0 - h, 1.0)),
            (Legend::UpperRight, (1.0 - w, 1.0), (1.0 - h, 1.0)),
            (Legend::LowerRight, (1.0 - w, 1.0), (0.0, h)),
            (Legend::LowerLeft, (0.0, w), (0.0, h)),
        ];
        let covered = |(_, (x0, x1), (y0, y1)): &(Legend, (f64, f64), (f64, f64))| {
            samples
                .iter()
                .filter(|p| p.0 >= *x0 && p.0 <= *x1 && p.1 >= *y0 && p.1 <= *y1)
                .count()
        };
        corners
            .iter()
            .min_by_key(|c| covered(c))
            .map(|c| c.0)
            .unwrap_or(Legend::UpperLeft)
    }

    fn draw<X, Y>(
        &self,
        path: &Path,
        xs: X,
        ys: Y,
        legend: Legend,
        offsets: &[Vec<(i32, i32)>],
        snap: (f64, f64),
    ) -> anyhow::Result<()>
    where
        X: AsRangedCoord<Value = f64>,
        Y: AsRangedCoord<Value = f64>,
        X::CoordDescType: ValueFormatter<f64>,
        Y::CoordDescType: ValueFormatter<f64>,
    {
        let root = BitMapBackend::new(path, SIZE).into_drawing_area();
        root.fill(&WHITE).map_err(|e| anyhow!("{e:?}"))?;
        let mut chart = ChartBuilder::on(&root)
            .caption(
                &self.title,
                (FONT, caption_size(&root, &self.title, 30, 20)),
            )
            .margin(20)
            .x_label_area_size(70)
            .y_label_area_size(100)
            .build_cartesian_2d(xs, ys)
            .map_err(|e| anyhow!("{e:?}"))?;
        chart
            .configure_mesh()
            .x_desc(&self.x_label)
            .y_desc(&self.y_label)
            .label_style((FONT, 20))
            .axis_desc_style((FONT, 24))
            .light_line_style(RGBColor(235, 235, 235))
            .bold_line_style(RGBColor(205, 205, 205))
            .x_labels(8)
            .y_labels(8)
            .x_label_formatter(&|v| tick_label(*v, snap.0))
            .y_label_formatter(&|v| tick_label(*v, snap.1))
            .draw()
            .map_err(|e| anyhow!("{e:?}"))?;
        for (s, offsets) in self.series.iter().zip(offsets) {
            let c = s.color;
            let pts: Vec<(f64, f64)> = s
                .points
                .iter()
                .copied()
                .filter(|p| p.0.is_finite() && p.1.is_finite())
                .filter(|p| (!self.x_log || p.0 > 0.0) && (!self.y_log || p.1 > 0.0))
                .collect();
            let legend_style = ShapeStyle::from(&c).stroke_width(3);
            match s.mark {
                Mark::Line | Mark::LineDots => {
                    chart
                        .draw_series(LineSeries::new(
                            pts.clone(),
                            ShapeStyle::from(&c).stroke_width(3),
                        ))
                        .map_err(|e| anyhow!("{e:?}"))?
                        .label(&s.label)
                        .legend(move |(x, y)| {
                            PathElement::new(vec![(x, y), (x + 30, y)], legend_style)
                        });
                    if s.mark == Mark::LineDots {
                        chart
                            .draw_series(pts.iter().map(|p| Circle::new(*p, 5, c.filled())))
                            .map_err(|e| anyhow!("{e:?}"))?;
                    }
                }
                Mark::Dashed => {
                    chart
                        .draw_series(DashedLineSeries::new(
                            pts.clone(),
                            12,
                            8,
                            ShapeStyle::from(&c).stroke_width(3),
                        ))
                        .map_err(|e| anyhow!("{e:?}"))?
                        .label(&s.label)
                        .legend(move |(x, y)| {
                            EmptyElement::at((x, y))
                                + PathElement::new(vec![(0, 0), (12, 0)], legend_style)
                                + PathElement::new(vec![(18, 0), (30, 0)], legend_style)
                        });
                }
                Mark::Dots => {
                    chart
                        .draw_series(pts.iter().map(|p| Circle::new(*p, 4, c.filled())))
                        .map_err(|e| anyhow!("{e:?}"))?
                        .label(&s.label)
                        .legend(move |(x, y)| Circle::new((x + 15, y), 5, c.filled()));
                }
                Mark::Circles => {
                    chart
                        .draw_series(
                            pts.iter()
                                .map(|p| Circle::new(*p, 7, ShapeStyle::from(&c).stroke_width(2))),
                        )
                        .map_err(|e| anyhow!("{e:?}"))?
                        .label(&s.label)
                        .legend(move |(x, y)| {
                            Circle::new((x + 15, y), 7, ShapeStyle::from(&c).stroke_width(2))
                        });
                }
                Mark::Triangles => {
                    chart
                        .draw_series(pts.iter().map(|p| {
                            TriangleMarker::new(*p, 9, ShapeStyle::from(&c).stroke_width(2))
                        }))
                        .map_err(|e| anyhow!("{e:?}"))?
                        .label(&s.label)
                        .legend(move |(x, y)| {
                            TriangleMarker::new(
                                (x + 15, y),
                                9,
                                ShapeStyle::from(&c).stroke_width(2),
                            )
                        });
                }
            }
            if !s.labels.is_empty() {
                let font = (FONT, 17).into_font().color(&c);
                chart
                    .draw_series(
                        s.points
                            .iter()
                            .zip(&s.labels)
                            .zip(offsets)
                            .filter(|((p, _), _)| pts.contains(p))
                            .map(|((p, l), o)| {
                                EmptyElement::at(*p) + Text::new(l.clone(), *o, font.clone())
                            }),
                    )
                    .map_err(|e| anyhow!("{e:?}"))?;
            }
        }
        let pos = match legend {
            Legend::Auto | Legend::UpperLeft => SeriesLabelPosition::UpperLeft,
            Legend::UpperRight => SeriesLabelPosition::UpperRight,
            Legend::LowerLeft => SeriesLabelPosition::LowerLeft,
            Legend::LowerRight => SeriesLabelPosition::LowerRight,
        };
        chart
            .configure_series_labels()
            .position(pos)
            .background_style(WHITE.mix(0.85))
            .border_style(RGBColor(160, 160, 160))
            .label_font((FONT, 20))
            .margin(12)
            .draw()
            .map_err(|e| anyhow!("{e:?}"))?;
        root.present().map_err(|e| anyhow!("{e:?}"))?;
        Ok(())
    }
}

/// Tick values of a log axis over [lo, hi]: labelled ones (powers of ten, and 2 and 5 or
/// every digit times them when the range spans few decades, so that there are at least three)
/// and light grid ones (every digit times a power of ten).
pub fn log_ticks(lo: f64, hi: f64) -> (Vec<f64>, Vec<f64>) {
    if !(lo > 0.0 && hi > lo && hi.is_finite()) {
        return (Vec::new(), Vec::new());
    }
    let (k0, k1) = (lo.log10().floor() as i32, hi.log10().ceil() as i32);
    let pick = |mantissas: &[f64]| -> Vec<f64> {
        (k0..=k1)
            .flat_map(|k| mantissas.iter().map(move |m| m * 10f64.powi(k)))
            .map(|v| crate::metrics::round_sig(v, 3))
            .filter(|v| *v >= lo * (1.0 - 1e-9) && *v <= hi * (1.0 + 1e-9))
            .collect()
    };
    let sets: [&[f64]; 4] = [
        &[1.0],
        &[1.0, 2.0, 5.0],
        &[1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0, 9.0],
        &[
            1.0, 1.2, 1.4, 1.6, 1.8, 2.0, 2.5, 3.0, 3.5, 4.0, 4.5, 5.0, 6.0, 7.0, 8.0, 9.0,
        ],
    ];
    let mut major = Vec::new();
    for set in sets {
        major = pick(set);
        if major.len() >= 3 {
            break;
        }
    }
    if major.len() < 3 {
        // Less than about a fifth of a decade: evenly spaced ticks, the largest 1-2-5 step
        // that gives at least three.
        let mag = 10f64.powf((hi - lo).log10().floor());
        let ticks = |step: f64| -> Vec<f64> {
            ((lo / step).ceil() as i64..=(hi / step).floor() as i64)
                .map(|k| crate::metrics::round_sig(k as f64 * step, 6))
                .collect()
        };
        major = [0.5, 0.2, 0.1, 0.05]
            .iter()
            .map(|m| ticks(m * mag))
            .find(|t| t.len() >= 3)
            .unwrap_or_default();
    }
    let minor = pick(&[1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0, 9.0]);
    (major, minor)
}

/// The label of a tick of a linear axis spanning `span`: [`short`], and 0 for a value within
/// 1e-9 of the span of zero (plotters steps its ticks by repeated addition, which can land on
/// -1.1e-16 instead of 0). A `span` of 0 (log axes) snaps nothing.
pub fn tick_label(v: f64, span: f64) -> String {
    if v.abs() <= 1e-9 * span {
        "0".into()
    } else {
        short(v)
    }
}

/// A compact tick label: plain for moderate magnitudes, scientific otherwise.
pub fn short(v: f64) -> String {
    let a = v.abs();
    if v == 0.0 {
        "0".into()
    } else if !(1e-3..1e5).contains(&a) {
        let s = format!("{v:.1e}");
        s.replace("e0", "").replace(".0e", "e")
    } else {
        let s = format!("{v:.4}");
        let s = s.trim_end_matches('0').trim_end_matches('.');
        s.to_string()
    }
}

/// The colours of series that are told apart by order (Okabe & Ito's colour-blind-safe set,
/// and a grey).
pub const PALETTE: [RGBColor; 7] = [
    RGBColor(0, 114, 178),
    RGBColor(213, 94, 0),
    RGBColor(0, 158, 115),
    RGBColor(204, 121, 167),
    RGBColor(230, 159, 0),
    RGBColor(86, 180, 233),
    RGBColor(120, 120, 120),
];

/// Fixed colours for the schemes and the references, by name prefix.
pub fn color_for(label: &str) -> RGBColor {
    let l = label.to_lowercase();
    let table: [(&str, RGBColor); 21] = [
        // Shifting variants (issue 13): a darker shade of their scheme's colour.
        ("shifting-off", RGBColor(120, 120, 120)),
        ("geometric-fit-shifting", RGBColor(0, 80, 45)),
        ("shifting", RGBColor(120, 45, 0)),
        ("wendland", RGBColor(0, 114, 178)),
        ("cubic", RGBColor(213, 94, 0)),
        ("geometric-fit", RGBColor(0, 150, 90)),
        ("interpolation-fit", RGBColor(0, 150, 90)),
        ("geometric", RGBColor(213, 94, 0)),
        ("interpolation", RGBColor(213, 94, 0)),
        ("modified-kernel-correction", RGBColor(204, 121, 167)),
        ("kernel-correction", RGBColor(0, 114, 178)),
        ("kgc", RGBColor(86, 180, 233)),
        ("ccsf", RGBColor(230, 159, 0)),
        ("plain", RGBColor(120, 120, 120)),
        ("none", RGBColor(120, 120, 120)),
        ("exact", RGBColor(0, 0, 0)),
        ("analytic", RGBColor(0, 0, 0)),
        ("martin", RGBColor(0, 0, 0)),
        ("koshizuka", RGBColor(0, 114, 178)),
        ("experiment", RGBColor(0, 0, 0)),
        ("sph", RGBColor(213, 94, 0)),
    ];
    for (k, c) in table {
        if l.contains(k) {
            return c;
        }
    }
    // Other labels: a stable colour from a hash of the name.
    let palette = PALETTE;
    let h = l
        .bytes()
        .fold(7u32, |a, b| a.wrapping_mul(31).wrapping_add(b as u32));
    palette[(h as usize) % palette.len()]
}

/// A map of particles coloured by a scalar field, with a colour bar.
#[derive(Clone, Debug)]
pub struct ParticleMap {
    /// Title.
    pub title: String,
    /// Name and unit of the field, for the colour bar.
    pub field_label: String,
    /// Positions (m) and the field value of each particle.
    pub particles: Vec<((f64, f64), f64)>,
    /// Particles drawn in grey (walls).
    pub walls: Vec<(f64, f64)>,
    /// Arrows drawn over the particles (a velocity field): the foot and the arrow itself (m,
    /// in the positions' length), so the caller chooses the scale and says it in the title.
    pub arrows: Vec<((f64, f64), (f64, f64))>,
    /// Colour range; `None` fits the data.
    pub range: Option<(f64, f64)>,
    /// Length scale to divide positions by, and the axis unit label (e.g. 1e-3, "mm").
    pub length_unit: (f64, &'static str),
    /// Marker radius (px).
    pub radius: u32,
}

/// A perceptually ordered colour map (viridis-like, 5 anchors).
pub fn colormap(t: f64) -> RGBColor {
    let anchors = [
        (68.0, 1.0, 84.0),
        (59.0, 82.0, 139.0),
        (33.0, 145.0, 140.0),
        (94.0, 201.0, 98.0),
        (253.0, 231.0, 37.0),
    ];
    let t = if t.is_finite() {
        t.clamp(0.0, 1.0)
    } else {
        0.0
    } * 4.0;
    let k = (t.floor() as usize).min(3);
    let f = t - k as f64;
    let (a, b) = (anchors[k], anchors[k + 1]);
    let mix = |x: f64, y: f64| (x + (y - x) * f).round() as u8;
    RGBColor(mix(a.0, b.0), mix(a.1, b.1), mix(a.2, b.2))
}

impl ParticleMap {
    /// Draws the map into a PNG file; axes keep the aspect ratio of the data.
    pub fn save(&self, path: &Path) -> anyhow::Result<()> {
        init_font();
        let (scale, unit) = self.length_unit;
        let all = self
            .particles
            .iter()
            .map(|p| p.0)
            .chain(self.walls.iter().copied());
        let (mut x0, mut x1, mut y0, mut y1) = (
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::INFINITY,
            f64::NEG_INFINITY,
        );
        for (x, y) in all {
            x0 = x0.min(x / scale);
            x1 = x1.max(x / scale);
            y0 = y0.min(y / scale);
            y1 = y1.max(y / scale);
        }
        anyhow::ensure!(x0.is_finite(), "no particle to draw in {}", path.display());
        let pad = 0.04 * (x1 - x0).max(y1 - y0).max(1e-12);
        let (x0, x1, y0, y1) = (x0 - pad, x1 + pad, y0 - pad, y1 + pad);
        let (vmin, vmax) = self.range.unwrap_or_else(|| {
            let (a, b) = self
                .particles
                .iter()
                .map(|p| p.1)
                .filter(|v| v.is_finite())
                .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
                    (a.min(v), b.max(v))
                });
            if a < b { (a, b) } else { (a - 0.5, a + 0.5) }
        });
        // Canvas sized so that the plot area keeps the data's aspect ratio (equal axes).
        let bar_w = 190u32;
        let plot_w = (SIZE.0 - bar_w - 120) as f64;
        let aspect = (y1 - y0) / (x1 - x0);
        let height = ((plot_w * aspect) as u32 + 150).clamp(380, 1400);
        let canvas = (SIZE.0, height);
        let root = BitMapBackend::new(path, canvas).into_drawing_area();
        root.fill(&WHITE).map_err(|e| anyhow!("{e:?}"))?;
        let (left, right) = root.split_horizontally(canvas.0 - bar_w);
        let mut chart = ChartBuilder::on(&left)
            .caption(
                &self.title,
                (FONT, caption_size(&left, &self.title, 28, 15)),
            )
            .margin(15)
            .x_label_area_size(60)
            .y_label_area_size(90)
            .build_cartesian_2d(x0..x1, y0..y1)
            .map_err(|e| anyhow!("{e:?}"))?;
        chart
            .configure_mesh()
            .disable_mesh()
            .x_desc(format!("x ({unit})"))
            .y_desc(format!("y ({unit})"))
            .label_style((FONT, 18))
            .axis_desc_style((FONT, 22))
            .x_label_formatter(&|v| tick_label(*v, x1 - x0))
            .y_label_formatter(&|v| tick_label(*v, y1 - y0))
            .draw()
            .map_err(|e| anyhow!("{e:?}"))?;
        let grey = RGBColor(170, 170, 170);
        chart
            .draw_series(
                self.walls
                    .iter()
                    .map(|&(x, y)| Circle::new((x / scale, y / scale), self.radius, grey.filled())),
            )
            .map_err(|e| anyhow!("{e:?}"))?;
        let span = (vmax - vmin).max(1e-300);
        chart
            .draw_series(self.particles.iter().map(|&((x, y), v)| {
                Circle::new(
                    (x / scale, y / scale),
                    self.radius,
                    colormap((v - vmin) / span).filled(),
                )
            }))
            .map_err(|e| anyhow!("{e:?}"))?;
        let ink = RGBColor(200, 30, 30);
        for &((x, y), (u, v)) in &self.arrows {
            let (a, b) = ((x / scale, y / scale), ((x + u) / scale, (y + v) / scale));
            // The head: two strokes at +-25 degrees back from the tip, a quarter of the length.
            let (dx, dy) = (a.0 - b.0, a.1 - b.1);
            let (c, s) = (25f64.to_radians().cos(), 25f64.to_radians().sin());
            let head = |sign: f64| {
                (
                    b.0 + 0.25 * (c * dx - sign * s * dy),
                    b.1 + 0.25 * (sign * s * dx + c * dy),
                )
            };
            chart
                .draw_series([
                    PathElement::new(vec![a, b], ink.stroke_width(2)),
                    PathElement::new(vec![head(1.0), b, head(-1.0)], ink.stroke_width(2)),
                ])
                .map_err(|e| anyhow!("{e:?}"))?;
        }
        // Colour bar.
        colour_bar(&right, &self.field_label, vmin, vmax)?;
        root.present().map_err(|e| anyhow!("{e:?}"))?;
        Ok(())
    }
}

/// The colour bar of a map: the colour map from `vmin` to `vmax` with its ticks, captioned
/// `label`, in the area `right`.
fn colour_bar(
    right: &DrawingArea<BitMapBackend, plotters::coord::Shift>,
    label: &str,
    vmin: f64,
    vmax: f64,
) -> anyhow::Result<()> {
    let span = (vmax - vmin).max(1e-300);
    let mut bar = ChartBuilder::on(right)
        .margin_top(70)
        .margin_bottom(75)
        .margin_right(95)
        .y_label_area_size(0)
        .right_y_label_area_size(85)
        .caption(label, (FONT, 18))
        .build_cartesian_2d(0.0..1.0, vmin..vmax)
        .map_err(|e| anyhow!("{e:?}"))?;
    bar.configure_mesh()
        .disable_mesh()
        .disable_x_axis()
        .label_style((FONT, 16))
        .y_label_formatter(&|v| tick_label(*v, vmax - vmin))
        .draw()
        .map_err(|e| anyhow!("{e:?}"))?;
    let n = 100;
    bar.draw_series((0..n).map(|k| {
        let a = vmin + span * k as f64 / n as f64;
        let b = vmin + span * (k + 1) as f64 / n as f64;
        Rectangle::new(
            [(0.0, a), (1.0, b)],
            colormap((k as f64 + 0.5) / n as f64).filled(),
        )
    }))
    .map_err(|e| anyhow!("{e:?}"))?;
    Ok(())
}

/// One colour per time (SPH dots and the analytic line of the same time alike): the series'
/// labels end in `t = ... ms`.
pub fn colour_by_time(series: &mut [Series]) {
    let palette = &PALETTE[..4];
    let mut times: Vec<String> = Vec::new();
    for s in series.iter_mut() {
        let Some(k) = s.label.find("t = ") else {
            s.color = RGBColor(0, 0, 0);
            continue;
        };
        let key = s.label[k..].to_string();
        let idx = times.iter().position(|x| *x == key).unwrap_or_else(|| {
            times.push(key);
            times.len() - 1
        });
        s.color = palette[idx % palette.len()];
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn log_ticks_label_every_range() {
        let (major, minor) = log_ticks(0.0065, 0.0155);
        assert_eq!(major, vec![0.007, 0.008, 0.009, 0.01]);
        assert!(minor.contains(&0.007) && minor.contains(&0.01));
        assert_eq!(log_ticks(0.5, 2000.0).0, vec![1.0, 10.0, 100.0, 1000.0]);
        assert_eq!(log_ticks(0.15, 3.0).0, vec![0.2, 0.5, 1.0, 2.0]);
        let (narrow, _) = log_ticks(0.0071, 0.0079);
        assert!(narrow.len() >= 3, "{narrow:?}");
        assert!(log_ticks(0.0, 1.0).0.is_empty());
    }

    #[test]
    fn round_off_ticks_read_zero() {
        assert_eq!(tick_label(-1.1e-16, 0.8), "0");
        assert_eq!(tick_label(0.1, 0.8), "0.1");
        // A log axis (span 0) keeps its small values.
        assert_eq!(tick_label(1e-12, 0.0), "1e-12");
    }

    #[test]
    fn auto_legend_avoids_the_data() {
        let mut c = LineChart::new("t", "x", "y");
        // A rising line fills the lower left and upper right corners.
        c.add(Series::new(
            "rising",
            (0..20).map(|k| (k as f64, k as f64)).collect(),
            Mark::Line,
        ));
        let l = c.emptiest_corner((0.0, 19.0), (0.0, 19.0));
        assert!(matches!(l, Legend::UpperLeft | Legend::LowerRight), "{l:?}");
        let mut c = LineChart::new("t", "x", "y");
        c.add(Series::new(
            "falling",
            (0..20).map(|k| (k as f64, 19.0 - k as f64)).collect(),
            Mark::Line,
        ));
        assert_eq!(
            c.emptiest_corner((0.0, 19.0), (0.0, 19.0)),
            Legend::UpperRight
        );
    }
}

/// A map of a scalar over a grid of two parameters (a process map): one coloured cell per
/// grid point, labelled with its value and an optional second line, with a colour bar and
/// optional curves drawn over it (a regime boundary).
#[derive(Clone, Debug)]
pub struct HeatMap {
    /// Title.
    pub title: String,
    /// x-axis label with unit.
    pub x_label: String,
    /// y-axis label with unit.
    pub y_label: String,
    /// Name and unit of the field, for the colour bar.
    pub field_label: String,
    /// The grid's x values (ascending) and y values (ascending).
    pub x: Vec<f64>,
    /// See `x`.
    pub y: Vec<f64>,
    /// `values[j][i]` at (x[i], y[j]); NaN draws a grey cell.
    pub values: Vec<Vec<f64>>,
    /// A second line of text in each cell (same layout as `values`), or empty.
    pub notes: Vec<Vec<String>>,
    /// Curves over the map, clipped to it: label and points.
    pub curves: Vec<(String, Vec<(f64, f64)>)>,
}

impl HeatMap {
    /// The edges of the cells along one axis: midpoints between grid values, and half a
    /// spacing beyond the ends.
    fn edges(v: &[f64]) -> Vec<f64> {
        let n = v.len();
        if n == 1 {
            return vec![0.5 * v[0], 1.5 * v[0]];
        }
        let mut e = Vec::with_capacity(n + 1);
        e.push(v[0] - 0.5 * (v[1] - v[0]));
        for k in 0..n - 1 {
            e.push(0.5 * (v[k] + v[k + 1]));
        }
        e.push(v[n - 1] + 0.5 * (v[n - 1] - v[n - 2]));
        e
    }

    /// Draws the map into a PNG file.
    pub fn save(&self, path: &Path) -> anyhow::Result<()> {
        init_font();
        anyhow::ensure!(
            !self.x.is_empty() && self.values.len() == self.y.len(),
            "a heat map needs a value per grid point ({})",
            path.display()
        );
        let (ex, ey) = (Self::edges(&self.x), Self::edges(&self.y));
        let (x0, x1) = (ex[0], ex[ex.len() - 1]);
        let (y0, y1) = (ey[0], ey[ey.len() - 1]);
        let finite = self.values.iter().flatten().filter(|v| v.is_finite());
        let (vmin, vmax) = finite.fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| {
            (a.min(v), b.max(v))
        });
        let (vmin, vmax) = if vmin < vmax {
            (vmin, vmax)
        } else if vmin.is_finite() {
            (vmin - 0.5, vmin + 0.5)
        } else {
            (0.0, 1.0)
        };
        let root = BitMapBackend::new(path, SIZE).into_drawing_area();
        root.fill(&WHITE).map_err(|e| anyhow!("{e:?}"))?;
        let bar_w = 190u32;
        let (left, right) = root.split_horizontally(SIZE.0 - bar_w);
        let mut chart = ChartBuilder::on(&left)
            .caption(
                &self.title,
                (FONT, caption_size(&left, &self.title, 24, 15)),
            )
            .margin(15)
            .x_label_area_size(60)
            .y_label_area_size(90)
            .build_cartesian_2d(x0..x1, y0..y1)
            .map_err(|e| anyhow!("{e:?}"))?;
        chart
            .configure_mesh()
            .disable_mesh()
            .x_desc(&self.x_label)
            .y_desc(&self.y_label)
            .label_style((FONT, 18))
            .axis_desc_style((FONT, 22))
            .x_label_formatter(&|v| tick_label(*v, x1 - x0))
            .y_label_formatter(&|v| tick_label(*v, y1 - y0))
            .draw()
            .map_err(|e| anyhow!("{e:?}"))?;
        let span = vmax - vmin;
        for (j, row) in self.values.iter().enumerate() {
            for (i, &v) in row.iter().enumerate() {
                let c = if v.is_finite() {
                    colormap((v - vmin) / span)
                } else {
                    RGBColor(190, 190, 190)
                };
                chart
                    .draw_series([Rectangle::new(
                        [(ex[i], ey[j]), (ex[i + 1], ey[j + 1])],
                        c.filled(),
                    )])
                    .map_err(|e| anyhow!("{e:?}"))?;
                // Dark text on the light end of the map, white on the dark end.
                let ink = if v.is_finite() && (v - vmin) / span > 0.6 {
                    BLACK
                } else {
                    WHITE
                };
                let note = self.notes.get(j).and_then(|r| r.get(i));
                let text = if v.is_finite() {
                    format!("{v:.1}")
                } else {
                    "-".into()
                };
                let style = TextStyle::from((FONT, 20).into_font()).color(&ink).pos(
                    plotters::style::text_anchor::Pos::new(
                        plotters::style::text_anchor::HPos::Center,
                        plotters::style::text_anchor::VPos::Center,
                    ),
                );
                let small = TextStyle::from((FONT, 15).into_font()).color(&ink).pos(
                    plotters::style::text_anchor::Pos::new(
                        plotters::style::text_anchor::HPos::Center,
                        plotters::style::text_anchor::VPos::Center,
                    ),
                );
                chart
                    .draw_series([Text::new(text, (self.x[i], self.y[j]), style)])
                    .map_err(|e| anyhow!("{e:?}"))?;
                if let Some(n) = note {
                    let below = self.y[j] - 0.22 * (ey[j + 1] - ey[j]);
                    chart
                        .draw_series([Text::new(n.clone(), (self.x[i], below), small.clone())])
                        .map_err(|e| anyhow!("{e:?}"))?;
                }
            }
        }
        let ink = RGBColor(200, 30, 30);
        for (label, pts) in &self.curves {
            let inside: Vec<(f64, f64)> = pts
                .iter()
                .copied()
                .filter(|&(x, y)| x >= x0 && x <= x1 && y >= y0 && y <= y1)
                .collect();
            if inside.len() >= 2 {
                chart
                    .draw_series(LineSeries::new(inside, ink.stroke_width(3)))
                    .map_err(|e| anyhow!("{e:?}"))?
                    .label(label.clone())
                    .legend(move |(x, y)| {
                        PathElement::new(vec![(x, y), (x + 20, y)], ink.stroke_width(3))
                    });
                chart
                    .configure_series_labels()
                    .background_style(WHITE.mix(0.85))
                    .border_style(BLACK)
                    .label_font((FONT, 16))
                    .position(SeriesLabelPosition::UpperLeft)
                    .draw()
                    .map_err(|e| anyhow!("{e:?}"))?;
            }
        }
        colour_bar(&right, &self.field_label, vmin, vmax)?;
        root.present().map_err(|e| anyhow!("{e:?}"))?;
        Ok(())
    }
}
