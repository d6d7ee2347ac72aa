//! PNG plots of a shaking run's layer records ([`LayerRecorder`]).
//!
//! Each figure is drawn with `plotters` into an in-memory RGB buffer, encoded as PNG and written
//! atomically ([`crate::atomic::write_atomic`]). Text uses DejaVu Sans embedded in the binary
//! (`crates/output/assets/fonts/`, Bitstream Vera licence), so no system font is needed.
//!
//! Layers are labelled by their mid-depth below the top of the layered zone (the deposit
//! surface when the layers span the deposit), in mm for zones shallower than 1 m and in m
//! otherwise. Non-finite values and r_u = `None` leave gaps in the lines; a lone point is drawn as
//! a dot, so a single record still gives a readable figure.

use std::path::{Path, PathBuf};
use std::sync::OnceLock;

use ab_glyph::{point, Font, FontRef, Glyph, PxScale, ScaleFont};
use plotters::coord::types::RangedCoordf64;
use plotters::coord::Shift;
use plotters::drawing::DrawingAreaErrorKind;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, VPos};
use plotters_backend::{BackendColor, BackendCoord, BackendTextStyle, DrawingErrorKind};
use quicksand_soil::layers::{LayerRecorder, LayerSample, Sample};
use quicksand_soil::STANDARD_GRAVITY_M_S2;

use crate::atomic::write_atomic;
use crate::OutputError;

mod element_test;

pub use element_test::{write_cyclic_simple_shear_plots, CYCLIC_SIMPLE_SHEAR_PLOT_FILES};

/// Width of every figure (px).
pub const WIDTH_PX: u32 = 1000;
/// Height of every figure (px), except `acceleration.png` (see [`acceleration_height_px`]).
pub const HEIGHT_PX: u32 = 700;
/// The files [`write_shaking_plots`] writes, in order.
pub const PLOT_FILES: [&str; 6] = [
    "acceleration.png",
    "excess_pore_pressure.png",
    "pore_pressure_ratio.png",
    "coordination.png",
    "stress_strain.png",
    "profiles.png",
];

/// r_u axes are clipped to this range at most (-); larger values (a layer with a tiny
/// sigma'_v0) run off the top.
const RATIO_AXIS_LIMITS: (f64, f64) = (-0.5, 2.0);
/// Width of the legend column (px).
pub(crate) const LEGEND_PX: u32 = 190;
pub(crate) const FONT: &str = "sans-serif";
const FONT_BYTES: &[u8] = include_bytes!("../assets/fonts/DejaVuSans.ttf");

/// Most layers given their own panel (acceleration, stress-strain) or legend entry; with more
/// layers, this many are chosen evenly over the depth, the top and bottom layers included.
pub const MAX_SHOWN_LAYERS: usize = 24;

/// Height of `acceleration.png` (px) for `layers` layers: one panel per shown layer (at most
/// [`MAX_SHOWN_LAYERS`]) plus the base input, max([`HEIGHT_PX`], 100 + 80 (panels)).
pub fn acceleration_height_px(layers: usize) -> u32 {
    let panels = layers.min(MAX_SHOWN_LAYERS) as u32 + 1;
    HEIGHT_PX.max(100 + 80 * panels)
}

/// Indices of the layers shown of `n` (bottom layer = 0), shallowest first.
fn shown_layers(n: usize) -> Vec<usize> {
    if n <= MAX_SHOWN_LAYERS {
        return (0..n).rev().collect();
    }
    let last = (MAX_SHOWN_LAYERS - 1) as f64;
    let mut idx: Vec<usize> = (0..MAX_SHOWN_LAYERS)
        .map(|i| ((n - 1) as f64 * (1.0 - i as f64 / last)).round() as usize)
        .collect();
    idx.dedup();
    idx
}

/// Writes the six PNG figures of [`PLOT_FILES`] into `dir` (created if missing) and returns
/// their paths:
///
/// - `acceleration.png`: laboratory horizontal acceleration (g) against time (s), one panel per
///   layer from the shallowest down, the base input in the last panel, all on one scale;
/// - `excess_pore_pressure.png`: excess pore pressure (kPa) against time, one line per layer;
/// - `pore_pressure_ratio.png`: r_u (-, by the buoyant geostatic sigma'_v0) against time,
///   dashed lines at 0.9 and 1.0;
/// - `coordination.png`: coordination number (-) against time;
/// - `stress_strain.png`: shear stress tau_xz (kPa) against shear strain gamma_xz (%), one panel
///   per layer;
/// - `profiles.png`: r_u and vertical effective stress (kPa) against depth at the records nearest
///   to `profile_times_s` (s; non-finite ones are ignored; none given: the first and last
///   records).
///
/// Fails with [`OutputError::Plot`] when the recorder has no records or no layers, and with
/// [`OutputError::File`] when a file cannot be written ([`OutputError::Draw`] and
/// [`OutputError::Png`] when drawing or encoding fails).
pub fn write_shaking_plots(
    recorder: &LayerRecorder,
    profile_times_s: &[f64],
    dir: &Path,
) -> Result<Vec<PathBuf>, OutputError> {
    let data = Data::new(recorder).map_err(|message| OutputError::Plot {
        path: dir.to_path_buf(),
        message,
    })?;
    std::fs::create_dir_all(dir).map_err(|source| OutputError::File {
        action: "cannot create folder",
        path: dir.to_path_buf(),
        source,
    })?;
    let n = data.depths.len();
    let mut written = Vec::with_capacity(PLOT_FILES.len());
    for name in PLOT_FILES {
        let path = dir.join(name);
        let height = if name == "acceleration.png" {
            acceleration_height_px(n)
        } else {
            HEIGHT_PX
        };
        render(&path, WIDTH_PX, height, |root| match name {
            "acceleration.png" => acceleration(root, &data, recorder),
            "excess_pore_pressure.png" => history(
                root,
                &data,
                "Excess pore pressure",
                "excess pore pressure (kPa)",
                |l| l.excess_pore_pressure_pa / 1e3,
                &[],
                None,
            ),
            "pore_pressure_ratio.png" => history(
                root,
                &data,
                "Pore-pressure ratio r_u = u_excess / σ'v0 (buoyant geostatic σ'v0)",
                "r_u (-)",
                |l| l.pore_pressure_ratio.unwrap_or(f64::NAN),
                &[0.9, 1.0],
                Some(RATIO_AXIS_LIMITS),
            ),
            "coordination.png" => history(
                root,
                &data,
                "Coordination number",
                "coordination number (-)",
                |l| l.state.coordination,
                &[],
                None,
            ),
            "stress_strain.png" => stress_strain(root, &data),
            _ => profiles(root, &data, profile_times_s),
        })?;
        written.push(path);
    }
    Ok(written)
}

/// What the figures share: the records, the layer labels and colours.
struct Data<'a> {
    samples: &'a [Sample],
    /// Mid-depth of each layer below the top of the layers (m), bottom layer first.
    depths: Vec<f64>,
    /// Zone height (m).
    height_m: f64,
    unit: DepthUnit,
}

impl<'a> Data<'a> {
    fn new(recorder: &'a LayerRecorder) -> Result<Self, String> {
        let samples = recorder.samples();
        if samples.is_empty() {
            return Err("the recorder has no records".into());
        }
        let layers = recorder.layers();
        if layers.count == 0 {
            return Err("the recorder has no layers".into());
        }
        let top = layers.top_m();
        let depths: Vec<f64> = (0..layers.count).map(|k| top - layers.mid_m(k)).collect();
        let height_m = top - layers.z_base_m;
        let unit = DepthUnit::for_height(height_m);
        Ok(Self {
            samples,
            depths,
            height_m,
            unit,
        })
    }

    fn times(&self) -> impl Iterator<Item = f64> + Clone + '_ {
        self.samples.iter().map(|s| s.time_s)
    }

    /// Layers from the shallowest down (indices, bottom layer = 0).
    fn shallow_first(&self) -> impl Iterator<Item = usize> {
        (0..self.depths.len()).rev()
    }

    /// The layers given a panel or a legend entry, shallowest first: all of them up to
    /// [`MAX_SHOWN_LAYERS`], else that many spread evenly from the top layer to the bottom one.
    fn shown(&self) -> Vec<usize> {
        shown_layers(self.depths.len())
    }

    fn label(&self, k: usize) -> String {
        self.unit
            .label(self.depths[k], self.height_m / self.depths.len() as f64)
    }

    fn colour(&self, k: usize) -> RGBColor {
        let n = self.depths.len();
        palette(n - 1 - k, n)
    }

    /// The value `f` of layer `k` at every record (NaN where the layer is missing).
    fn series(&self, k: usize, f: impl Fn(&LayerSample) -> f64) -> Vec<f64> {
        self.samples
            .iter()
            .map(|s| s.layers.get(k).map(&f).unwrap_or(f64::NAN))
            .collect()
    }
}

/// Depth display unit.
#[derive(Clone, Copy)]
struct DepthUnit {
    per_m: f64,
    name: &'static str,
}

impl DepthUnit {
    fn for_height(height_m: f64) -> Self {
        if height_m.abs() < 1.0 {
            Self {
                per_m: 1e3,
                name: "mm",
            }
        } else {
            Self {
                per_m: 1.0,
                name: "m",
            }
        }
    }

    fn label(&self, depth_m: f64, spacing_m: f64) -> String {
        let decimals = if spacing_m * self.per_m >= 1.0 { 1 } else { 2 };
        format!("{:.*} {}", decimals, depth_m * self.per_m, self.name)
    }
}

/// A drawing failure: the plotting library's error, kept as the source of
/// [`OutputError::Draw`].
pub(crate) struct DrawError(Box<dyn std::error::Error + Send + Sync>);

impl<E: std::error::Error + Send + Sync + 'static> From<DrawingAreaErrorKind<E>> for DrawError {
    fn from(e: DrawingAreaErrorKind<E>) -> Self {
        Self(Box::new(e))
    }
}

pub(crate) type Area<'b> = DrawingArea<Canvas<'b>, Shift>;
pub(crate) type Drawn = Result<(), DrawError>;
type Chart<'a, 'b> = ChartContext<'a, Canvas<'b>, Cartesian2d<RangedCoordf64, RangedCoordf64>>;

/// The embedded font, parsed once; `None` if it cannot be read.
fn font() -> Option<&'static FontRef<'static>> {
    static PARSED: OnceLock<Option<FontRef<'static>>> = OnceLock::new();
    PARSED
        .get_or_init(|| FontRef::try_from_slice(FONT_BYTES).ok())
        .as_ref()
}

/// Registers the embedded font with plotters (its own text layout is used for nothing but
/// fallbacks: [`Canvas`] draws the text).
fn register_font() -> Result<&'static FontRef<'static>, String> {
    static REGISTERED: OnceLock<bool> = OnceLock::new();
    let ok = *REGISTERED.get_or_init(|| {
        plotters::style::register_font(FONT, FontStyle::Normal, FONT_BYTES).is_ok()
    });
    match font() {
        Some(f) if ok => Ok(f),
        _ => Err("the embedded font cannot be read".into()),
    }
}

/// The bitmap backend with its own text drawing: glyphs placed at their side bearings with
/// kerning and anti-aliased coverage (plotters 0.3.7's `ab_glyph` text drops the side bearings,
/// which spaces letters unevenly).
pub(crate) struct Canvas<'b> {
    inner: BitMapBackend<'b>,
    font: &'static FontRef<'static>,
}

impl Canvas<'_> {
    /// Positioned glyphs of `text` at pixel size `size`, the origin at the top left of the line,
    /// with the line's width and height (px).
    fn layout(&self, text: &str, size: f64) -> (Vec<Glyph>, f32, f32) {
        let scale = PxScale::from(size.max(1.0) as f32);
        let scaled = self.font.as_scaled(scale);
        let mut glyphs = Vec::with_capacity(text.len());
        let mut pen = 0.0f32;
        let mut prev = None;
        for c in text.chars() {
            let id = scaled.glyph_id(c);
            if let Some(p) = prev {
                pen += scaled.kern(p, id);
            }
            glyphs.push(id.with_scale_and_position(scale, point(pen, scaled.ascent())));
            pen += scaled.h_advance(id);
            prev = Some(id);
        }
        (glyphs, pen, scaled.ascent() - scaled.descent())
    }
}

type CanvasError = DrawingErrorKind<<BitMapBackend<'static> as DrawingBackend>::ErrorType>;

impl DrawingBackend for Canvas<'_> {
    type ErrorType = <BitMapBackend<'static> as DrawingBackend>::ErrorType;

    fn get_size(&self) -> (u32, u32) {
        self.inner.get_size()
    }

    fn ensure_prepared(&mut self) -> Result<(), CanvasError> {
        self.inner.ensure_prepared()
    }

    fn present(&mut self) -> Result<(), CanvasError> {
        self.inner.present()
    }

    fn draw_pixel(&mut self, point: BackendCoord, color: BackendColor) -> Result<(), CanvasError> {
        self.inner.draw_pixel(point, color)
    }

    fn draw_line<S: plotters_backend::BackendStyle>(
        &mut self,
        from: BackendCoord,
        to: BackendCoord,
        style: &S,
    ) -> Result<(), CanvasError> {
        self.inner.draw_line(from, to, style)
    }

    fn draw_rect<S: plotters_backend::BackendStyle>(
        &mut self,
        upper_left: BackendCoord,
        bottom_right: BackendCoord,
        style: &S,
        fill: bool,
    ) -> Result<(), CanvasError> {
        self.inner.draw_rect(upper_left, bottom_right, style, fill)
    }

    fn draw_path<S: plotters_backend::BackendStyle, I: IntoIterator<Item = BackendCoord>>(
        &mut self,
        path: I,
        style: &S,
    ) -> Result<(), CanvasError> {
        self.inner.draw_path(path, style)
    }

    fn draw_circle<S: plotters_backend::BackendStyle>(
        &mut self,
        center: BackendCoord,
        radius: u32,
        style: &S,
        fill: bool,
    ) -> Result<(), CanvasError> {
        self.inner.draw_circle(center, radius, style, fill)
    }

    fn fill_polygon<S: plotters_backend::BackendStyle, I: IntoIterator<Item = BackendCoord>>(
        &mut self,
        vert: I,
        style: &S,
    ) -> Result<(), CanvasError> {
        self.inner.fill_polygon(vert, style)
    }

    fn blit_bitmap(
        &mut self,
        pos: BackendCoord,
        (iw, ih): (u32, u32),
        src: &[u8],
    ) -> Result<(), CanvasError> {
        self.inner.blit_bitmap(pos, (iw, ih), src)
    }

    fn estimate_text_size<TStyle: BackendTextStyle>(
        &self,
        text: &str,
        style: &TStyle,
    ) -> Result<(u32, u32), CanvasError> {
        let (_, w, h) = self.layout(text, style.size());
        Ok((w.ceil() as u32, h.ceil() as u32))
    }

    fn draw_text<TStyle: BackendTextStyle>(
        &mut self,
        text: &str,
        style: &TStyle,
        pos: BackendCoord,
    ) -> Result<(), CanvasError> {
        let color = style.color();
        if color.alpha == 0.0 {
            return Ok(());
        }
        let (glyphs, w, h) = self.layout(text, style.size());
        let (w, h) = (w.ceil() as i32, h.ceil() as i32);
        let anchor = style.anchor();
        let dx = match anchor.h_pos {
            HPos::Left => 0,
            HPos::Right => -w,
            HPos::Center => -w / 2,
        };
        let dy = match anchor.v_pos {
            VPos::Top => 0,
            VPos::Center => -h / 2,
            VPos::Bottom => -h,
        };
        let transform = style.transform();
        for glyph in glyphs {
            let Some(outline) = self.font.outline_glyph(glyph) else {
                continue;
            };
            let bounds = outline.px_bounds();
            let (x0, y0) = (bounds.min.x as i32 + dx, bounds.min.y as i32 + dy);
            let mut result = Ok(());
            outline.draw(|x, y, coverage| {
                if result.is_err() || coverage <= 0.0 {
                    return;
                }
                let (tx, ty) = transform.transform(x0 + x as i32, y0 + y as i32);
                result = self.inner.draw_pixel(
                    (pos.0 + tx, pos.1 + ty),
                    BackendColor {
                        alpha: color.alpha * f64::from(coverage.min(1.0)),
                        rgb: color.rgb,
                    },
                );
            });
            result?;
        }
        Ok(())
    }
}

/// Labels plotters draws on an axis unless told otherwise (its mesh default).
pub(crate) const LABELS: usize = 11;

/// Tick labels for an axis spanning `(lo, hi)` on which plotters places at most `labels` labels:
/// with as many decimals as the spacing of the ticks plotters actually draws there needs, and
/// more until no two of them read the same (scientific notation, with as many digits, for
/// spacings below 1e-4 or values from 1e6), and no "-0".
pub(crate) fn ticks((lo, hi): (f64, f64), labels: usize) -> impl Fn(&f64) -> String {
    let step = (hi - lo).abs() / 5.0;
    let scientific = !(step >= 1e-4 && lo.abs().max(hi.abs()) < 1e6);
    let points: Vec<f64> = if lo.is_finite() && hi.is_finite() && lo != hi {
        RangedCoordf64::from(lo.min(hi)..lo.max(hi)).key_points(labels)
    } else {
        Vec::new()
    };
    let spacing = points
        .windows(2)
        .map(|w| (w[1] - w[0]).abs())
        .fold(f64::INFINITY, f64::min);
    let mut digits = if scientific {
        2
    } else if spacing.is_finite() && spacing > 0.0 {
        (-spacing.log10() - 1e-9).ceil().clamp(0.0, 9.0) as usize
    } else {
        1
    };
    let distinct = |digits: usize| {
        let texts: Vec<String> = points
            .iter()
            .map(|v| tick_text(*v, digits, scientific))
            .collect();
        texts.windows(2).all(|w| w[0] != w[1])
    };
    while digits < 9 && !distinct(digits) {
        digits += 1;
    }
    move |v: &f64| tick_text(*v, digits, scientific)
}

/// `v` with `digits` decimals (of the mantissa, when `scientific`), without "-0".
fn tick_text(v: f64, digits: usize, scientific: bool) -> String {
    if scientific {
        return if v == 0.0 {
            "0".into()
        } else {
            format!("{v:.digits$e}")
        };
    }
    let s = format!("{v:.digits$}");
    match s.strip_prefix('-') {
        Some(rest) if rest.chars().all(|c| c == '0' || c == '.') => rest.to_string(),
        _ => s,
    }
}

/// Draws a `width` x `height` figure with `draw`, encodes it as PNG and writes it atomically.
pub(crate) fn render(
    path: &Path,
    width: u32,
    height: u32,
    draw: impl FnOnce(&Area<'_>) -> Drawn,
) -> Result<(), OutputError> {
    let plot_err = |message: String| OutputError::Plot {
        path: path.to_path_buf(),
        message,
    };
    let font = register_font().map_err(plot_err)?;
    let mut rgb = vec![255u8; width as usize * height as usize * 3];
    {
        let root = Canvas {
            inner: BitMapBackend::with_buffer(&mut rgb, (width, height)),
            font,
        }
        .into_drawing_area();
        let result = root
            .fill(&WHITE)
            .map_err(DrawError::from)
            .and_then(|()| draw(&root))
            .and_then(|()| root.present().map_err(DrawError::from));
        result.map_err(|e| OutputError::Draw {
            path: path.to_path_buf(),
            source: e.0,
        })?;
    }
    let png = encode_png(&rgb, width, height).map_err(|source| OutputError::Png {
        path: path.to_path_buf(),
        source,
    })?;
    write_atomic(path, &png)
}

fn encode_png(rgb: &[u8], width: u32, height: u32) -> Result<Vec<u8>, png::EncodingError> {
    let mut out = Vec::new();
    let mut encoder = png::Encoder::new(&mut out, width, height);
    encoder.set_color(png::ColorType::Rgb);
    encoder.set_depth(png::BitDepth::Eight);
    let mut writer = encoder.write_header()?;
    writer.write_image_data(rgb)?;
    writer.finish()?;
    Ok(out)
}

/// Line colour `i` of `n`: a categorical palette up to ten, a dark-to-light ramp beyond.
pub(crate) fn palette(i: usize, n: usize) -> RGBColor {
    const TEN: [(u8, u8, u8); 10] = [
        (31, 119, 180),
        (255, 127, 14),
        (44, 160, 44),
        (214, 39, 40),
        (148, 103, 189),
        (140, 86, 75),
        (227, 119, 194),
        (127, 127, 127),
        (188, 189, 34),
        (23, 190, 207),
    ];
    if n <= TEN.len() {
        let (r, g, b) = TEN[i % TEN.len()];
        return RGBColor(r, g, b);
    }
    const RAMP: [(f64, f64, f64); 5] = [
        (68.0, 1.0, 84.0),
        (59.0, 82.0, 139.0),
        (33.0, 145.0, 140.0),
        (94.0, 201.0, 98.0),
        (220.0, 200.0, 30.0),
    ];
    let t = i as f64 / (n - 1).max(1) as f64 * (RAMP.len() - 1) as f64;
    let j = (t.floor() as usize).min(RAMP.len() - 2);
    let f = t - j as f64;
    let mix = |a: f64, b: f64| (a + f * (b - a)).round().clamp(0.0, 255.0) as u8;
    let (a, b) = (RAMP[j], RAMP[j + 1]);
    RGBColor(mix(a.0, b.0), mix(a.1, b.1), mix(a.2, b.2))
}

/// Whether `v` can be drawn: finite and small enough that axis arithmetic stays finite.
pub(crate) fn plottable(v: f64) -> bool {
    v.is_finite() && v.abs() <= 1e300
}

/// The plottable range of `values`, widened to include `include`, padded by 5 % and never empty.
pub(crate) fn range(values: impl IntoIterator<Item = f64>, include: &[f64]) -> (f64, f64) {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for v in values.into_iter().chain(include.iter().copied()) {
        if plottable(v) {
            lo = lo.min(v);
            hi = hi.max(v);
        }
    }
    if lo > hi {
        return (0.0, 1.0);
    }
    let span = hi - lo;
    let scale = lo.abs().max(hi.abs());
    if span <= 1e-9 * scale {
        let d = if scale > 0.0 { 0.05 * scale } else { 1.0 };
        return (lo - d, hi + d);
    }
    (lo - 0.05 * span, hi + 0.05 * span)
}

/// `range` limited to `limits`.
fn limited(r: (f64, f64), limits: Option<(f64, f64)>) -> (f64, f64) {
    match limits {
        Some((a, b)) => {
            let (lo, hi) = (r.0.max(a), r.1.min(b));
            if hi > lo {
                (lo, hi)
            } else {
                (a, b)
            }
        }
        None => r,
    }
}

/// Polyline pieces of `points`: broken at non-finite points and clipped to `y_lo ..= y_hi`.
fn pieces(
    points: impl IntoIterator<Item = (f64, f64)>,
    (y_lo, y_hi): (f64, f64),
) -> Vec<Vec<(f64, f64)>> {
    let finite = |p: &(f64, f64)| plottable(p.0) && plottable(p.1);
    let inside = |p: &(f64, f64)| p.1 >= y_lo && p.1 <= y_hi;
    let mut out: Vec<Vec<(f64, f64)>> = Vec::new();
    let mut cur: Vec<(f64, f64)> = Vec::new();
    let mut prev: Option<(f64, f64)> = None;
    let mut flush = |cur: &mut Vec<(f64, f64)>| {
        if !cur.is_empty() {
            out.push(std::mem::take(cur));
        }
    };
    for p in points {
        if !finite(&p) {
            flush(&mut cur);
            prev = None;
            continue;
        }
        match prev {
            None => {
                if inside(&p) {
                    cur.push(p);
                }
            }
            Some(a) => match clip_segment(a, p, y_lo, y_hi) {
                None => flush(&mut cur),
                Some((s, e)) => {
                    if cur.last() != Some(&s) {
                        flush(&mut cur);
                        cur.push(s);
                    }
                    cur.push(e);
                    if e != p {
                        flush(&mut cur);
                    }
                }
            },
        }
        prev = Some(p);
    }
    flush(&mut cur);
    out
}

/// The part of segment `a`-`b` with y in `lo ..= hi`, if any.
fn clip_segment(
    a: (f64, f64),
    b: (f64, f64),
    lo: f64,
    hi: f64,
) -> Option<((f64, f64), (f64, f64))> {
    let dy = b.1 - a.1;
    let (mut t0, mut t1) = (0.0f64, 1.0f64);
    if dy == 0.0 {
        if a.1 < lo || a.1 > hi {
            return None;
        }
    } else {
        let (ta, tb) = ((lo - a.1) / dy, (hi - a.1) / dy);
        let (enter, leave) = if ta < tb { (ta, tb) } else { (tb, ta) };
        t0 = t0.max(enter);
        t1 = t1.min(leave);
        if t0 > t1 {
            return None;
        }
    }
    let at = |t: f64| {
        if t == 0.0 {
            a
        } else if t == 1.0 {
            b
        } else {
            (a.0 + t * (b.0 - a.0), a.1 + t * dy)
        }
    };
    Some((at(t0), at(t1)))
}

/// Draws `points` as lines, a lone point as a dot.
fn draw_line(
    chart: &mut Chart<'_, '_>,
    points: impl IntoIterator<Item = (f64, f64)>,
    y_range: (f64, f64),
    colour: RGBColor,
    markers: bool,
) -> Drawn {
    for piece in pieces(points, y_range) {
        if markers || piece.len() == 1 {
            chart.draw_series(piece.iter().map(|&p| Circle::new(p, 3, colour.filled())))?;
        }
        if piece.len() > 1 {
            chart.draw_series(LineSeries::new(piece, colour.stroke_width(2)))?;
        }
    }
    Ok(())
}

fn dashed_hline(
    chart: &mut Chart<'_, '_>,
    (x0, x1): (f64, f64),
    y: f64,
    colour: RGBColor,
) -> Drawn {
    chart.draw_series(DashedLineSeries::new(
        [(x0, y), (x1, y)],
        8,
        6,
        colour.stroke_width(1),
    ))?;
    Ok(())
}

/// A legend column: a heading and one coloured line per entry.
pub(crate) fn legend(area: &Area<'_>, heading: &str, entries: &[(String, RGBColor)]) -> Drawn {
    let (_, h) = area.dim_in_pixel();
    area.draw(&Text::new(heading.to_string(), (8, 14), (FONT, 15)))?;
    if entries.is_empty() {
        return Ok(());
    }
    let top = 44i32;
    let step = ((h as i32 - top - 10) / entries.len() as i32).clamp(6, 22);
    let size = (step - 4).clamp(6, 15);
    for (i, (label, colour)) in entries.iter().enumerate() {
        let y = top + i as i32 * step;
        area.draw(&PathElement::new(
            vec![(10, y), (38, y)],
            colour.stroke_width(3),
        ))?;
        area.draw(&Text::new(
            label.clone(),
            (46, y - size / 2 - 1),
            (FONT, size),
        ))?;
    }
    Ok(())
}

pub(crate) fn title<'b>(root: &Area<'b>, text: &str) -> Result<Area<'b>, DrawError> {
    Ok(root.titled(text, (FONT, 22))?)
}

/// One panel of `(label, values)` lines against time.
#[allow(clippy::too_many_arguments)]
fn history(
    root: &Area<'_>,
    data: &Data<'_>,
    heading: &str,
    y_desc: &str,
    f: impl Fn(&LayerSample) -> f64,
    dashed: &[f64],
    limits: Option<(f64, f64)>,
) -> Drawn {
    let body = title(root, heading)?;
    let (w, _) = body.dim_in_pixel();
    let (plot, key) = body.split_horizontally(w.saturating_sub(LEGEND_PX));
    let lines: Vec<(usize, Vec<f64>)> = data
        .shallow_first()
        .map(|k| (k, data.series(k, &f)))
        .collect();
    let x_range = range(data.times(), &[]);
    let y_range = limited(
        range(lines.iter().flat_map(|(_, v)| v.iter().copied()), dashed),
        limits,
    );
    let mut chart = ChartBuilder::on(&plot)
        .margin(12)
        .x_label_area_size(48)
        .y_label_area_size(78)
        .build_cartesian_2d(x_range.0..x_range.1, y_range.0..y_range.1)?;
    let (fx, fy) = (ticks(x_range, LABELS), ticks(y_range, LABELS));
    chart
        .configure_mesh()
        .x_desc("time (s)")
        .y_desc(y_desc)
        .x_labels(LABELS)
        .y_labels(LABELS)
        .x_label_formatter(&fx)
        .y_label_formatter(&fy)
        .label_style((FONT, 15))
        .axis_desc_style((FONT, 17))
        .draw()?;
    for &y in dashed {
        dashed_hline(&mut chart, x_range, y, RGBColor(60, 60, 60))?;
    }
    for (k, values) in &lines {
        draw_line(
            &mut chart,
            data.times().zip(values.iter().copied()),
            y_range,
            data.colour(*k),
            false,
        )?;
    }
    let entries: Vec<(String, RGBColor)> = data
        .shown()
        .into_iter()
        .map(|k| (data.label(k), data.colour(k)))
        .collect();
    legend(&key, "depth below surface", &entries)
}

/// Stacked panels of laboratory acceleration, shallowest shown layer on top, base input at the
/// bottom.
fn acceleration(root: &Area<'_>, data: &Data<'_>, recorder: &LayerRecorder) -> Drawn {
    let body = title(root, "Horizontal acceleration (laboratory frame)")?;
    let g = STANDARD_GRAVITY_M_S2;
    let mut traces: Vec<(String, RGBColor, Vec<f64>)> = data
        .shown()
        .into_iter()
        .map(|k| {
            let a = recorder.layer_acceleration_m_s2(k);
            let a = if a.len() == data.samples.len() {
                a.iter().map(|x| x / g).collect()
            } else {
                vec![f64::NAN; data.samples.len()]
            };
            (data.label(k), data.colour(k), a)
        })
        .collect();
    traces.push((
        "base input".into(),
        RGBColor(0, 0, 0),
        data.samples
            .iter()
            .map(|s| s.base.acceleration_m_s2 / g)
            .collect(),
    ));
    let peak = traces
        .iter()
        .flat_map(|t| t.2.iter())
        .filter(|v| plottable(**v))
        .fold(0.0f64, |m, v| m.max(v.abs()));
    let y_range = range([-peak, peak], &[]);
    let x_range = range(data.times(), &[]);
    let (_, h) = body.dim_in_pixel();
    let axis_px = 48u32;
    let n = traces.len() as u32;
    let panel = (h.saturating_sub(axis_px) / n).max(1);
    let breaks: Vec<u32> = (1..n).map(|i| i * panel).collect();
    let panels = body.split_by_breakpoints::<u32, u32, _, _>([], breaks);
    for (i, (area, (label, colour, values))) in panels.iter().zip(&traces).enumerate() {
        let last = i + 1 == traces.len();
        let (w, _) = area.dim_in_pixel();
        let (plot, key) = area.split_horizontally(w.saturating_sub(LEGEND_PX));
        let mut chart = ChartBuilder::on(&plot)
            .margin_left(12)
            .margin_right(12)
            .margin_top(9)
            .margin_bottom(if last { 0 } else { 9 })
            .x_label_area_size(if last { axis_px } else { 0 })
            .y_label_area_size(78)
            .build_cartesian_2d(x_range.0..x_range.1, y_range.0..y_range.1)?;
        let (fx, fy) = (ticks(x_range, LABELS), ticks(y_range, 5));
        let mut mesh = chart.configure_mesh();
        mesh.y_desc("a (g)")
            .x_label_formatter(&fx)
            .y_label_formatter(&fy)
            .x_labels(LABELS)
            .y_labels(5)
            .label_style((FONT, 13))
            .axis_desc_style((FONT, 14));
        if last {
            mesh.x_desc("time (s)");
        }
        mesh.draw()?;
        draw_line(
            &mut chart,
            data.times().zip(values.iter().copied()),
            y_range,
            *colour,
            false,
        )?;
        let (_, kh) = key.dim_in_pixel();
        let y = (kh.saturating_sub(if last { axis_px } else { 0 }) / 2) as i32;
        key.draw(&PathElement::new(
            vec![(10, y), (38, y)],
            colour.stroke_width(3),
        ))?;
        key.draw(&Text::new(label.clone(), (46, y - 8), (FONT, 15)))?;
    }
    Ok(())
}

/// tau_xz against gamma_xz, one panel per shown layer.
fn stress_strain(root: &Area<'_>, data: &Data<'_>) -> Drawn {
    let body = title(root, "Shear stress-strain loops")?;
    let shown = data.shown();
    let n = shown.len();
    let cols = ((n as f64 * 1.4).sqrt().ceil() as usize).clamp(1, n);
    let rows = n.div_ceil(cols);
    let small = rows > 3;
    for (area, k) in body.split_evenly((rows, cols)).iter().zip(shown) {
        let gamma = data.series(k, |l| l.shear_strain * 100.0);
        // The Love-Weber stress is compression positive; its xz component is minus the shear
        // traction the soil above exerts in +x on the soil below, which rises with gamma.
        let tau = data.series(k, |l| -l.state.shear_stress_xz_pa / 1e3);
        let pts: Vec<(f64, f64)> = gamma.iter().copied().zip(tau.iter().copied()).collect();
        let x_range = range(pts.iter().filter(|p| plottable(p.1)).map(|p| p.0), &[]);
        let y_range = range(pts.iter().filter(|p| plottable(p.0)).map(|p| p.1), &[]);
        let mut chart = ChartBuilder::on(area)
            .margin(8)
            .caption(format!("depth {}", data.label(k)), (FONT, 15))
            .x_label_area_size(if small { 30 } else { 40 })
            .y_label_area_size(if small { 50 } else { 62 })
            .build_cartesian_2d(x_range.0..x_range.1, y_range.0..y_range.1)?;
        let x_labels = if cols > 4 { 3 } else { 5 };
        let (fx, fy) = (ticks(x_range, x_labels), ticks(y_range, 5));
        chart
            .configure_mesh()
            .x_desc("γxz = ∂ux/∂z (%)")
            .x_label_formatter(&fx)
            .y_label_formatter(&fy)
            .y_desc("τxz (kPa, tension positive)")
            .x_labels(x_labels)
            .y_labels(5)
            .label_style((FONT, if small { 11 } else { 13 }))
            .axis_desc_style((FONT, if small { 12 } else { 14 }))
            .draw()?;
        draw_line(&mut chart, pts, y_range, data.colour(k), false)?;
    }
    Ok(())
}

/// Record indices nearest to `times_s` (deduplicated, in time order); the first and last
/// records when no finite time is given.
fn profile_records(samples: &[Sample], times_s: &[f64]) -> Vec<usize> {
    let mut idx: Vec<usize> = times_s
        .iter()
        .filter(|t| t.is_finite())
        .filter_map(|&t| {
            samples
                .iter()
                .enumerate()
                .min_by(|a, b| (a.1.time_s - t).abs().total_cmp(&(b.1.time_s - t).abs()))
                .map(|(i, _)| i)
        })
        .collect();
    if idx.is_empty() {
        idx = vec![0, samples.len() - 1];
    }
    idx.sort_unstable();
    idx.dedup();
    idx
}

/// A time for a legend, with about three significant digits.
fn time_label(t: f64) -> String {
    let decimals = if t == 0.0 || !t.is_finite() {
        1
    } else {
        (2 - t.abs().log10().floor() as i32).clamp(0, 6) as usize
    };
    format!("t = {t:.decimals$} s")
}

/// A profile panel: its area, axis title, value of a layer and axis limits.
type Panel<'x, 'b> = (
    &'x Area<'b>,
    &'static str,
    fn(&LayerSample) -> f64,
    Option<(f64, f64)>,
);

/// r_u and sigma'_v against depth at the chosen records.
fn profiles(root: &Area<'_>, data: &Data<'_>, times_s: &[f64]) -> Drawn {
    let body = title(root, "Profiles with depth")?;
    let (w, _) = body.dim_in_pixel();
    let (plots, key) = body.split_horizontally(w.saturating_sub(LEGEND_PX));
    let (left, right) = {
        let (pw, _) = plots.dim_in_pixel();
        plots.split_horizontally(pw / 2)
    };
    let records = profile_records(data.samples, times_s);
    let per_m = data.unit.per_m;
    let depth_axis = |d: f64| -d * per_m;
    let y_range = range([-data.height_m * per_m, 0.0], &[]);
    let y_desc = format!("depth below surface ({})", data.unit.name);
    let mut entries = Vec::new();
    let panels: [Panel<'_, '_>; 2] = [
        (
            &left,
            "r_u (-)",
            |l| l.pore_pressure_ratio.unwrap_or(f64::NAN),
            Some(RATIO_AXIS_LIMITS),
        ),
        (
            &right,
            "σ'v (kPa)",
            |l| l.state.vertical_effective_stress_pa / 1e3,
            None,
        ),
    ];
    for (p, (area, x_desc, f, limits)) in panels.into_iter().enumerate() {
        let ratio = p == 0;
        let values: Vec<Vec<f64>> = records
            .iter()
            .map(|&i| data.samples[i].layers.iter().map(f).collect())
            .collect();
        let include: &[f64] = if ratio { &[0.0, 1.0] } else { &[0.0] };
        let x_range = limited(range(values.iter().flatten().copied(), include), limits);
        let (fx, fy) = (ticks(x_range, LABELS), ticks(y_range, LABELS));
        let mut chart = ChartBuilder::on(area)
            .margin(12)
            .x_label_area_size(48)
            .y_label_area_size(70)
            .build_cartesian_2d(x_range.0..x_range.1, y_range.0..y_range.1)?;
        chart
            .configure_mesh()
            .x_desc(x_desc)
            .y_desc(y_desc.as_str())
            .x_labels(LABELS)
            .y_labels(LABELS)
            .x_label_formatter(&fx)
            .y_label_formatter(&|v| fy(&-v))
            .label_style((FONT, 15))
            .axis_desc_style((FONT, 17))
            .draw()?;
        if ratio {
            chart.draw_series(DashedLineSeries::new(
                [(1.0, y_range.0), (1.0, y_range.1)],
                8,
                6,
                RGBColor(60, 60, 60).stroke_width(1),
            ))?;
        }
        for (j, (&i, v)) in records.iter().zip(&values).enumerate() {
            let colour = palette(j, records.len());
            // `pieces` clips the second coordinate: the value goes second.
            let swapped = v.iter().enumerate().map(|(k, &x)| {
                (
                    depth_axis(data.depths.get(k).copied().unwrap_or(f64::NAN)),
                    x,
                )
            });
            for piece in pieces(swapped, x_range) {
                let pts: Vec<(f64, f64)> = piece.iter().map(|&(y, x)| (x, y)).collect();
                chart.draw_series(pts.iter().map(|&q| Circle::new(q, 3, colour.filled())))?;
                if pts.len() > 1 {
                    chart.draw_series(LineSeries::new(pts, colour.stroke_width(2)))?;
                }
            }
            if ratio {
                entries.push((time_label(data.samples[i].time_s), colour));
            }
        }
    }
    legend(&key, "record", &entries)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pieces_break_at_gaps_and_clip_to_the_range() {
        let nan = f64::NAN;
        let p = pieces(
            [
                (0.0, 0.0),
                (1.0, 1.0),
                (2.0, nan),
                (3.0, 0.5),
                (4.0, 3.0),
                (5.0, 0.5),
            ],
            (0.0, 2.0),
        );
        assert_eq!(
            p,
            vec![
                vec![(0.0, 0.0), (1.0, 1.0)],
                vec![(3.0, 0.5), (3.6, 2.0)],
                vec![(4.4, 2.0), (5.0, 0.5)],
            ]
        );
        assert_eq!(
            pieces([(0.0, 5.0), (1.0, 6.0)], (0.0, 1.0)),
            Vec::<Vec<_>>::new()
        );
        assert_eq!(pieces([(0.0, 0.5)], (0.0, 1.0)), vec![vec![(0.0, 0.5)]]);
        // A segment crossing the whole band is kept as one piece.
        assert_eq!(
            pieces([(0.0, -1.0), (1.0, 3.0)], (0.0, 2.0)),
            vec![vec![(0.25, 0.0), (0.75, 2.0)]]
        );
    }

    #[test]
    fn ranges_are_never_empty() {
        assert_eq!(range([], &[]), (0.0, 1.0));
        assert_eq!(range([f64::NAN, f64::INFINITY, 1e305], &[]), (0.0, 1.0));
        assert_eq!(range([0.0, 0.0], &[]), (-1.0, 1.0));
        let (lo, hi) = range([2.0], &[]);
        assert!(lo < 2.0 && hi > 2.0);
        let (lo, hi) = range([0.0, 10.0], &[20.0]);
        assert!((lo + 1.0).abs() < 1e-12 && (hi - 21.0).abs() < 1e-12);
        assert_eq!(limited((-3.0, 5.0), Some((-0.5, 2.0))), (-0.5, 2.0));
        assert_eq!(limited((5.0, 6.0), Some((-0.5, 2.0))), (-0.5, 2.0));
        assert_eq!(limited((0.0, 1.0), Some((-0.5, 2.0))), (0.0, 1.0));
    }

    #[test]
    fn tick_labels_never_repeat() {
        // Spans from far below to far above a unit and offsets from zero to many spans: the
        // labels of the ticks plotters draws (its own key points) are all different, as on the
        // time axes of short records, where labels like "0.01 0.01 0.02" appeared.
        let mut checked = 0;
        for e in -5..=6 {
            for m in [1.0, 1.3, 2.2, 3.7, 5.0, 7.9] {
                let span = m * 10f64.powi(e);
                for offset in [0.0, 0.25, 1.0, 3.1, 17.0] {
                    for labels in [3, 5, LABELS] {
                        let (lo, hi) = (offset * span, offset * span + span);
                        let f = ticks((lo, hi), labels);
                        let points = RangedCoordf64::from(lo..hi).key_points(labels);
                        let texts: Vec<String> = points.iter().map(&f).collect();
                        let mut unique = texts.clone();
                        unique.dedup();
                        assert_eq!(unique, texts, "span {span:e} from {lo:e}, {labels} labels");
                        checked += 1;
                    }
                }
            }
        }
        assert_eq!(checked, 12 * 6 * 5 * 3);
    }

    #[test]
    fn tick_labels() {
        let f = ticks((-0.5, 0.5), 5);
        assert_eq!(f(&-0.0), "0.0");
        assert_eq!(f(&-0.2), "-0.2");
        assert_eq!(ticks((0.0, 400.0), 5)(&200.0), "200");
        assert_eq!(ticks((0.0, 1e-6), 5)(&5e-7), "5.00e-7");
        assert_eq!(ticks((0.0, 1e7), 5)(&0.0), "0");
    }

    #[test]
    fn shown_layers_are_spread_over_the_depth() {
        assert_eq!(shown_layers(3), vec![2, 1, 0]);
        let s = shown_layers(100);
        assert_eq!(s.len(), MAX_SHOWN_LAYERS);
        assert_eq!((s[0], s[s.len() - 1]), (99, 0));
        assert!(s.windows(2).all(|w| w[0] > w[1]));
    }

    #[test]
    fn profile_records_are_the_nearest() {
        let rec = |t: f64| Sample {
            time_s: t,
            base: Default::default(),
            layers: Vec::new(),
            surface_settlement_m: 0.0,
        };
        let s: Vec<Sample> = [0.0, 1.0, 2.0].into_iter().map(rec).collect();
        assert_eq!(profile_records(&s, &[1.9, 0.6, 2.2, f64::NAN]), vec![1, 2]);
        assert_eq!(profile_records(&s, &[]), vec![0, 2]);
        assert_eq!(profile_records(&s[..1], &[f64::NAN]), vec![0]);
    }
}
