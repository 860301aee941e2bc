//! Plots of a run (and overlays of a sweep) with `plotters`, as PNG and SVG. Text uses the
//! DejaVu Sans font shipped in `assets/` (through `ab_glyph`; no system fonts needed).
use crate::log::Log;
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::{register_font, FontStyle};
use std::path::{Path, PathBuf};
use std::sync::Once;

static FONT: &[u8] = include_bytes!("../assets/DejaVuSans.ttf");
static REGISTER: Once = Once::new();

/// Registers the shipped font as plotters' "sans-serif" (idempotent). With this crate in a
/// build, plotters has its `ab_glyph` font backend, which knows only registered fonts: other
/// plotters users in the same build (criterion's HTML reports) need this call too.
pub fn register_fonts() {
    register();
}

fn register() {
    REGISTER.call_once(|| {
        // The font is compiled in; registering it cannot fail for a valid TTF.
        let _ = register_font("sans-serif", FontStyle::Normal, FONT);
    });
}

const COLORS: [RGBColor; 10] = [
    RGBColor(31, 119, 180),
    RGBColor(214, 39, 40),
    RGBColor(44, 160, 44),
    RGBColor(255, 127, 14),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(127, 127, 127),
    RGBColor(188, 189, 34),
    RGBColor(23, 190, 207),
];

/// The k-th colour of the palette (it repeats after ten).
pub fn color(k: usize) -> RGBColor {
    COLORS[k % COLORS.len()]
}

/// One curve.
#[derive(Clone, Debug)]
pub struct Series {
    /// The legend entry.
    pub label: String,
    /// The abscissae (the time, s, in the run plots).
    pub xs: Vec<f64>,
    /// The ordinates, as many as `xs`.
    pub ys: Vec<f64>,
    /// The line colour.
    pub color: RGBColor,
    /// Drawn dashed rather than solid.
    pub dashed: bool,
}

/// One set of axes.
#[derive(Clone, Debug)]
pub struct Panel {
    /// The panel's title.
    pub title: String,
    /// The y-axis label (with its unit).
    pub y_label: String,
    /// The curves drawn.
    pub series: Vec<Series>,
}

/// Draws the panels stacked vertically into `STEM.png` and `STEM.svg`; returns both paths.
pub fn figure(stem: &Path, title: &str, panels: &[Panel]) -> Result<Vec<PathBuf>, String> {
    register();
    let w = 1100u32;
    let panel_h = if panels.len() > 4 { 210 } else { 300 };
    let h = 50 + panel_h * panels.len().max(1) as u32;
    let png_path = stem.with_extension("png");
    let svg_path = stem.with_extension("svg");
    let mut buf = vec![255u8; (w * h * 3) as usize];
    {
        let root = BitMapBackend::with_buffer(&mut buf, (w, h)).into_drawing_area();
        draw(&root, title, panels).map_err(|e| format!("{}: {e}", png_path.display()))?;
        root.present().map_err(|e| e.to_string())?;
    }
    write_png(&png_path, &buf, w, h)?;
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (w, h)).into_drawing_area();
        draw(&root, title, panels).map_err(|e| format!("{}: {e}", svg_path.display()))?;
        root.present().map_err(|e| e.to_string())?;
    }
    crate::output_file::write_whole(&svg_path, svg.as_bytes())?;
    Ok(vec![png_path, svg_path])
}

/// Encodes the image in memory, then writes it whole ([`crate::output_file`]).
fn write_png(path: &Path, rgb: &[u8], w: u32, h: u32) -> Result<(), String> {
    let mut bytes = Vec::new();
    {
        let mut enc = png::Encoder::new(&mut bytes, w, h);
        enc.set_color(png::ColorType::Rgb);
        enc.set_depth(png::BitDepth::Eight);
        let mut writer = enc
            .write_header()
            .map_err(|e| format!("{}: {e}", path.display()))?;
        writer
            .write_image_data(rgb)
            .map_err(|e| format!("{}: {e}", path.display()))?;
    }
    crate::output_file::write_whole(path, &bytes)
}

/// The points a curve is drawn with: about this many at most (every k-th, and the last).
const MAX_POINTS: usize = 3000;

fn stride(len: usize) -> usize {
    (len / MAX_POINTS).max(1)
}

/// The rows of a log a curve is drawn from (every [`stride`]-th and the last), so that a long
/// run's curves are built at the resolution they are drawn at.
fn plotted_rows(log: &Log) -> impl Iterator<Item = usize> + '_ {
    let rows = log.rows();
    (0..rows).step_by(stride(rows)).chain(
        (rows > 0 && !(rows - 1).is_multiple_of(stride(rows))).then_some(rows.wrapping_sub(1)),
    )
}

/// Column `c` of the plotted rows.
fn sampled(log: &Log, c: usize) -> Vec<f64> {
    plotted_rows(log).map(|r| log.get(r, c)).collect()
}

/// At most about [`MAX_POINTS`] points per curve.
fn points(s: &Series) -> Vec<(f64, f64)> {
    let stride = stride(s.xs.len());
    let mut p: Vec<(f64, f64)> =
        s.xs.iter()
            .zip(&s.ys)
            .step_by(stride)
            .map(|(x, y)| (*x, *y))
            .collect();
    if let (Some(x), Some(y)) = (s.xs.last(), s.ys.last()) {
        p.push((*x, *y));
    }
    p
}

fn draw<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    title: &str,
    panels: &[Panel],
) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
    root.fill(&WHITE)?;
    let root = root.titled(title, ("sans-serif", 24))?;
    let areas = root.split_evenly((panels.len().max(1), 1));
    for (area, panel) in areas.iter().zip(panels) {
        let (mut x0, mut x1, mut y0, mut y1) = (
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::INFINITY,
            f64::NEG_INFINITY,
        );
        for s in &panel.series {
            for (x, y) in s.xs.iter().zip(&s.ys) {
                if x.is_finite() && y.is_finite() {
                    x0 = x0.min(*x);
                    x1 = x1.max(*x);
                    y0 = y0.min(*y);
                    y1 = y1.max(*y);
                }
            }
        }
        if !x0.is_finite() {
            (x0, x1, y0, y1) = (0.0, 1.0, -1.0, 1.0);
        }
        if x1 <= x0 {
            x1 = x0 + 1.0;
        }
        let span = (y1 - y0).max(1e-9 * y0.abs().max(y1.abs())).max(1e-12);
        let (y0, y1) = (y0 - 0.08 * span, y1 + 0.08 * span);
        let mut chart = ChartBuilder::on(area)
            .caption(&panel.title, ("sans-serif", 17))
            .margin(8)
            .x_label_area_size(32)
            .y_label_area_size(78)
            .build_cartesian_2d(x0..x1, y0..y1)?;
        chart
            .configure_mesh()
            .x_desc("t (s)")
            .y_desc(panel.y_label.as_str())
            .label_style(("sans-serif", 13))
            .axis_desc_style(("sans-serif", 14))
            .y_label_formatter(&|v| format_tick(*v))
            .light_line_style(RGBColor(235, 235, 235))
            .draw()?;
        for s in &panel.series {
            let style = ShapeStyle::from(&s.color).stroke_width(2);
            let pts = points(s);
            let c = s.color;
            if s.dashed {
                chart
                    .draw_series(DashedLineSeries::new(pts, 8, 5, style))?
                    .label(s.label.as_str())
                    .legend(move |(x, y)| {
                        PathElement::new(vec![(x, y), (x + 20, y)], c.stroke_width(3))
                    });
            } else {
                chart
                    .draw_series(LineSeries::new(pts, style))?
                    .label(s.label.as_str())
                    .legend(move |(x, y)| {
                        PathElement::new(vec![(x, y), (x + 20, y)], c.stroke_width(3))
                    });
            }
        }
        if panel.series.iter().any(|s| !s.label.is_empty()) {
            chart
                .configure_series_labels()
                .background_style(WHITE.mix(0.85))
                .border_style(RGBColor(180, 180, 180))
                .label_font(("sans-serif", 13))
                .position(SeriesLabelPosition::UpperRight)
                .draw()?;
        }
    }
    Ok(())
}

fn format_tick(v: f64) -> String {
    let a = v.abs();
    if a < 1e-12 {
        "0".into()
    } else if !(1e-3..1e4).contains(&a) {
        format!("{v:.2e}")
    } else {
        let s = format!("{v:.4}");
        let s = s.trim_end_matches('0').trim_end_matches('.');
        s.to_string()
    }
}

fn series(log: &Log, col: usize, label: &str, color: RGBColor, dashed: bool) -> Series {
    Series {
        label: label.into(),
        xs: sampled(log, 0),
        ys: sampled(log, col),
        color,
        dashed,
    }
}

fn norm_series(log: &Log, c0: usize, label: &str, color: RGBColor) -> Series {
    let ys = plotted_rows(log)
        .map(|r| {
            (0..3)
                .map(|a| log.get(r, c0 + a).powi(2))
                .sum::<f64>()
                .sqrt()
        })
        .collect();
    Series {
        label: label.into(),
        xs: sampled(log, 0),
        ys,
        color,
        dashed: false,
    }
}

fn nonzero(log: &Log, c0: usize, width: usize) -> bool {
    (0..log.rows()).any(|r| (0..width).any(|a| log.get(r, c0 + a) != 0.0))
}

/// The plots of one run into `dir` (`position`, `velocity`, `efforts`, `force`, `joints`, as
/// selected); returns the files written.
pub fn plot_run(
    log: &Log,
    dir: &Path,
    title: &str,
    which: &[String],
) -> Result<Vec<PathBuf>, String> {
    let c = &log.cols;
    let mut files = Vec::new();
    let axes = ["x", "y", "z"];
    for kind in which {
        let panels: Vec<Panel> = match kind.as_str() {
            "position" | "velocity" => (0..3)
                .map(|a| {
                    let (des, act, unit, q) = if kind == "position" {
                        (c.x_des(a), c.x(a), "m", "position")
                    } else {
                        (c.v_des(a), c.v(a), "m/s", "velocity")
                    };
                    Panel {
                        title: format!("tool {q} {}", axes[a]),
                        y_label: format!(
                            "{}{} ({unit})",
                            if kind == "velocity" { "v" } else { "" },
                            axes[a]
                        ),
                        series: vec![
                            series(log, des, "desired", RGBColor(0, 0, 0), true),
                            series(log, act, "actual", color(0), false),
                        ],
                    }
                })
                .collect(),
            "efforts" => vec![Panel {
                title: "commanded joint efforts".into(),
                y_label: "τ (N·m or N)".into(),
                series: (0..c.n)
                    .map(|k| series(log, c.tau(k), &c.names[k], color(k), false))
                    .collect(),
            }],
            "force" => {
                let mut p = Vec::new();
                let groups = [
                    (
                        c.f_task(0),
                        "commanded task force F (Cartesian impedance)",
                        "F",
                    ),
                    (c.f_contact(0), "contact force on the robot", "F contact"),
                    (c.f_ext(0), "external (disturbance) force", "F ext"),
                    (c.sensor(0), "force sensor at the tool", "F sensor"),
                ];
                for (c0, t, name) in groups {
                    if nonzero(log, c0, 3) {
                        let mut s: Vec<Series> = (0..3)
                            .map(|a| {
                                series(log, c0 + a, &format!("{name} {}", axes[a]), color(a), false)
                            })
                            .collect();
                        s.push(norm_series(
                            log,
                            c0,
                            &format!("|{name}|"),
                            RGBColor(0, 0, 0),
                        ));
                        p.push(Panel {
                            title: t.into(),
                            y_label: "N".into(),
                            series: s,
                        });
                    }
                }
                if p.is_empty() {
                    continue;
                }
                p
            }
            "joints" => (0..c.n)
                .map(|k| Panel {
                    title: format!("joint {}", c.names[k]),
                    y_label: "q (rad or m)".into(),
                    series: vec![
                        series(log, c.q_des(k), "desired", RGBColor(0, 0, 0), true),
                        series(log, c.q(k), "actual", color(k), false),
                    ],
                })
                .collect(),
            _ => continue,
        };
        files.extend(figure(
            &dir.join(kind),
            &format!("{title}: {kind}"),
            &panels,
        )?);
    }
    Ok(files)
}

/// Overlays of several runs (a sweep): one figure per quantity into `dir`.
pub fn plot_sweep(
    runs: &[(String, &Log)],
    dir: &Path,
    title: &str,
) -> Result<Vec<PathBuf>, String> {
    let Some((_, first)) = runs.first() else {
        return Ok(Vec::new());
    };
    let c = first.cols.clone();
    let axes = ["x", "y", "z"];
    let mut files = Vec::new();
    let per_run = |col: &dyn Fn(&Log) -> Vec<f64>| -> Vec<Series> {
        runs.iter()
            .enumerate()
            .map(|(k, (label, log))| Series {
                label: label.clone(),
                xs: sampled(log, 0),
                ys: col(log),
                color: color(k),
                dashed: false,
            })
            .collect()
    };
    let norm = |c0: usize| {
        move |log: &Log| -> Vec<f64> {
            plotted_rows(log)
                .map(|r| {
                    (0..3)
                        .map(|a| log.get(r, c0 + a).powi(2))
                        .sum::<f64>()
                        .sqrt()
                })
                .collect()
        }
    };
    for (kind, unit) in [("position", "m"), ("velocity", "m/s")] {
        let panels: Vec<Panel> = (0..3)
            .map(|a| {
                let (des, act) = if kind == "position" {
                    (c.x_des(a), c.x(a))
                } else {
                    (c.v_des(a), c.v(a))
                };
                let mut s = vec![series(first, des, "desired", RGBColor(0, 0, 0), true)];
                s.extend(per_run(&|l: &Log| sampled(l, act)));
                Panel {
                    title: format!("tool {kind} {}", axes[a]),
                    y_label: format!("{} ({unit})", axes[a]),
                    series: s,
                }
            })
            .collect();
        files.extend(figure(
            &dir.join(format!("sweep_{kind}")),
            &format!("{title}: {kind}"),
            &panels,
        )?);
    }
    let mut force = vec![Panel {
        title: "|commanded task force F|".into(),
        y_label: "N".into(),
        series: per_run(&norm(c.f_task(0))),
    }];
    if runs.iter().any(|(_, l)| nonzero(l, c.f_contact(0), 3)) {
        force.push(Panel {
            title: "|contact force|".into(),
            y_label: "N".into(),
            series: per_run(&norm(c.f_contact(0))),
        });
    }
    if runs.iter().any(|(_, l)| nonzero(l, c.f_ext(0), 3)) {
        force.push(Panel {
            title: "|external force|".into(),
            y_label: "N".into(),
            series: per_run(&norm(c.f_ext(0))),
        });
    }
    files.extend(figure(
        &dir.join("sweep_force"),
        &format!("{title}: force"),
        &force,
    )?);
    let n = c.n;
    let effort_norm = move |log: &Log| -> Vec<f64> {
        plotted_rows(log)
            .map(|r| {
                (0..n)
                    .map(|k| log.get(r, log.cols.tau(k)).powi(2))
                    .sum::<f64>()
                    .sqrt()
            })
            .collect()
    };
    let errors = vec![
        Panel {
            title: "tool position error |x_des − x|".into(),
            y_label: "m".into(),
            series: per_run(&|l: &Log| sampled(l, c.pos_err())),
        },
        Panel {
            title: "joint error max |q_des − q|".into(),
            y_label: "rad or m".into(),
            series: per_run(&|l: &Log| sampled(l, c.q_err())),
        },
        Panel {
            title: "‖τ‖".into(),
            y_label: "N·m".into(),
            series: per_run(&effort_norm),
        },
    ];
    files.extend(figure(
        &dir.join("sweep_errors_efforts"),
        &format!("{title}: errors and efforts"),
        &errors,
    )?);
    Ok(files)
}
