//! Rerun output: streams a run to a Rerun viewer and/or records it to an `.rrd` file.
//!
//! # What is logged where
//! | entity path          | data                                                              | when       |
//! |----------------------|-------------------------------------------------------------------|------------|
//! | `particles`          | `AnnotationContext`: name and colour per class id                 | static     |
//! | `particles/<kind>`   | `Points2D` (`Points3D` in 3-D): positions, radius, class id, colours | each frame |
//! | `boundary`           | `Points2D` (`Points3D` in 3-D): wall particles, grey              | static     |
//! | `config`             | `TextDocument`: the resolved configuration (TOML as `text/plain`) | static     |
//! | `diagnostics/<name>` | `SeriesLines` name (static), then one `Scalars` per step          | each step  |
//!
//! In 2-D, `particles` and `boundary` also carry a static `Transform3D` scaling y by -1:
//! Rerun's 2-D view always draws +y downwards, the flip makes +y (against gravity) point up on
//! screen. In 3-D the root carries static `ViewCoordinates` "right-handed, Y up" (the
//! simulation's own: `y` against gravity, `z` across the breadth). The logged positions are
//! the simulation's own coordinates.
//!
//! With [`Colouring::Kind`] the colour of a point comes from its class id through the annotation
//! context; with [`Colouring::Density`] or [`Colouring::Speed`] every point gets an explicit
//! viridis colour from its value.
//!
//! # Timelines
//! Frames and diagnostics are logged on two timelines: [`STEP_TIMELINE`] (`step`, the step
//! number, a sequence) and [`TIME_TIMELINE`] (`sim_time`, the simulated time, a duration in
//! seconds). The wall-clock `log_time` timeline is disabled.
//!
//! # Blueprint
//! A default layout is sent with the stream: on the left a 2-D (in 3-D, a 3-D) view of
//! `particles/**` and `boundary` (with the configuration text in a second tab), on the right a
//! column with one time-series view per diagnostic.
//!
//! The `.rrd` footer is written when the sink is closed or dropped.

use std::path::PathBuf;

use anyhow::Context as _;
use rerun::blueprint::{
    Blueprint, ContainerLike, Horizontal, Spatial2DView, Spatial3DView, Tabs, TextDocumentView,
    TimeSeriesView, Vertical,
};
use rerun::external::re_uri::RedapUri;
use rerun::sink::{FileSink, GrpcSink};
use rerun::{
    entity_path, AnnotationContext, ApplicationId, Color, EntityPath, MediaType, Points2D,
    Points3D, RecordingStream, RecordingStreamBuilder, Rgba32, Scalars, SeriesLines, TextDocument,
    Transform3D, ViewCoordinates,
};

/// The default URL of a Rerun viewer's gRPC proxy (what `rerun` listens on when started).
pub const DEFAULT_URL: &str = "rerun+http://127.0.0.1:9876/proxy";

/// The sequence timeline holding the step number.
pub const STEP_TIMELINE: &str = "step";

/// The duration timeline holding the simulated time in seconds.
pub const TIME_TIMELINE: &str = "sim_time";

/// Colour of the static wall particles at `boundary`.
const BOUNDARY_COLOR: [u8; 4] = [140, 140, 140, 255];

/// Colour of a point whose value cannot be mapped (NaN or infinite).
const INVALID_COLOR: [u8; 4] = [255, 0, 255, 255];

/// Samples of the viridis colormap at t = 0, 1/8, ..., 1, interpolated linearly.
const VIRIDIS: [[u8; 3]; 9] = [
    [68, 1, 84],
    [71, 44, 122],
    [59, 81, 139],
    [44, 113, 142],
    [33, 144, 141],
    [39, 173, 129],
    [92, 200, 99],
    [170, 220, 50],
    [253, 231, 37],
];

/// Where the stream goes.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Target {
    /// Record to this `.rrd` file.
    File(PathBuf),
    /// Stream to a running viewer at this gRPC proxy URL (e.g. [`DEFAULT_URL`]).
    Connect(String),
    /// Record to the file and stream to the viewer at the URL.
    Both(PathBuf, String),
}

/// How particles are coloured.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Colouring {
    /// By kind, through the class colours of the annotation context.
    Kind,
    /// By density, one value per particle mapped through viridis.
    Density,
    /// By speed, one value per particle mapped through viridis.
    Speed,
}

/// One particle kind: entity `particles/<name>`, its class id and colour in the annotation context.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct KindStyle {
    /// Kind name; the last part of the entity path `particles/<name>` and the class label.
    pub name: String,
    /// Class id of this kind in the annotation context at `particles`.
    pub class_id: u16,
    /// Colour (RGBA, not premultiplied) of this kind's class.
    pub color: [u8; 4],
}

/// The positions (in `D` = 2 or 3 dimensions), and optionally one colouring value per point,
/// of one kind in one frame.
#[derive(Debug, Clone, Copy)]
pub struct FrameKind<'a, const D: usize> {
    /// Particle positions in simulation coordinates.
    pub positions: &'a [[f32; D]],
    /// One value per position (density or speed) for [`Colouring::Density`] and
    /// [`Colouring::Speed`]; ignored for [`Colouring::Kind`].
    pub values: Option<&'a [f32]>,
}

/// A kind as the sink keeps it: its entity path and class id.
#[derive(Debug)]
struct KindEntity {
    path: EntityPath,
    class_id: u16,
}

/// An open Rerun stream of one run; see the module documentation for its layout.
#[derive(Debug)]
pub struct RerunSink {
    rec: RecordingStream,
    kinds: Vec<KindEntity>,
    colouring: Colouring,
    dim: usize,
}

impl RerunSink {
    /// Opens the stream(s) of a `dim`-dimensional run (2 or 3); logs static: annotation
    /// context, the resolved configuration text (entity `config`, TOML text document), series
    /// styles for each diagnostic name (entities `diagnostics/<name>`), and sends a default
    /// blueprint: the 2-D (or 3-D) particle view beside a column of time-series views (one
    /// per diagnostic).
    /// Disables the wall-clock `log_time` timeline: the logged times depend only on the run.
    ///
    /// `app_id` must not be empty (Rerun replaces dots and unusual characters by `-`). Errors
    /// if the file cannot be created or the URL is not a `rerun+http://host:port/proxy` URL;
    /// an unreachable viewer is not an error here (the stream buffers and retries).
    #[allow(clippy::too_many_arguments)]
    pub fn create(
        app_id: &str,
        recording_id: &str,
        target: &Target,
        config_toml: &str,
        kinds: &[KindStyle],
        diagnostics: &[&str],
        colouring: Colouring,
        dim: usize,
    ) -> anyhow::Result<Self> {
        anyhow::ensure!(
            dim == 2 || dim == 3,
            "a recording is 2-D or 3-D, not {dim}-D"
        );
        let builder = RecordingStreamBuilder::new(ApplicationId::try_new(app_id)?)
            .recording_id(recording_id)
            .with_blueprint(default_blueprint(diagnostics, dim));
        let rec = match target {
            Target::File(path) => builder
                .save(path)
                .with_context(|| format!("creating Rerun recording {}", path.display()))?,
            Target::Connect(url) => builder
                .connect_grpc_opts(url.as_str())
                .with_context(|| format!("connecting to a Rerun viewer at {url}"))?,
            Target::Both(path, url) => {
                let file = FileSink::new(path)
                    .with_context(|| format!("creating Rerun recording {}", path.display()))?;
                builder
                    .set_sinks((file, GrpcSink::new(proxy_uri(url)?)))
                    .with_context(|| format!("connecting to a Rerun viewer at {url}"))?
            }
        };
        rec.set_log_time_enabled(false);

        rec.log_static(
            "particles",
            &AnnotationContext::new(
                kinds
                    .iter()
                    .map(|k| (k.class_id, k.name.as_str(), Rgba32::from(k.color))),
            ),
        )?;
        if dim == 2 {
            let flip_y = Transform3D::from_scale((1.0, -1.0, 1.0));
            rec.log_static("particles", &flip_y)?;
            rec.log_static("boundary", &flip_y)?;
        } else {
            rec.log_static("/", &ViewCoordinates::RIGHT_HAND_Y_UP())?;
        }
        rec.log_static(
            "config",
            &TextDocument::new(config_toml).with_media_type(MediaType::plain_text()),
        )?;
        for name in diagnostics {
            rec.log_static(
                diagnostic_path(name),
                &SeriesLines::new().with_names([*name]),
            )?;
        }

        let kinds = kinds
            .iter()
            .map(|k| KindEntity {
                path: entity_path!("particles", k.name),
                class_id: k.class_id,
            })
            .collect();
        Ok(Self {
            rec,
            kinds,
            colouring,
            dim,
        })
    }

    /// Static wall particles at entity `boundary` (grey), radius `radius`.
    pub fn log_boundary<const D: usize>(
        &self,
        positions: &[[f32; D]],
        radius: f32,
    ) -> anyhow::Result<()> {
        self.check_dim::<D>()?;
        let grey = [Color::from(Rgba32::from(BOUNDARY_COLOR))];
        if D == 3 {
            let points = Points3D::new(positions.iter().map(|p| [p[0], p[1], p[D - 1]]))
                .with_radii([radius])
                .with_colors(grey);
            self.rec.log_static("boundary", &points)?;
        } else {
            let points = Points2D::new(positions.iter().map(|p| [p[0], p[1]]))
                .with_radii([radius])
                .with_colors(grey);
            self.rec.log_static("boundary", &points)?;
        }
        Ok(())
    }

    fn check_dim<const D: usize>(&self) -> anyhow::Result<()> {
        anyhow::ensure!(
            D == self.dim,
            "{D}-D points logged to a {}-D recording",
            self.dim
        );
        Ok(())
    }

    /// One frame at timelines `step` = `step` and `sim_time` = `time` seconds. `frames[k]`
    /// holds the positions of kind k (same order as `kinds` in [`Self::create`]) and, for
    /// Density/Speed colouring, one value per point, mapped to viridis over `range` (values
    /// outside are clamped; NaN and infinite values are magenta). Without values, or with
    /// [`Colouring::Kind`], points are coloured by class via the annotation context.
    ///
    /// Errors if `frames` does not have one entry per kind, or a kind has values but not one
    /// per position.
    pub fn log_frame<const D: usize>(
        &self,
        step: u64,
        time: f64,
        frames: &[FrameKind<'_, D>],
        radius: f32,
        range: (f32, f32),
    ) -> anyhow::Result<()> {
        self.check_dim::<D>()?;
        anyhow::ensure!(
            frames.len() == self.kinds.len(),
            "log_frame got {} kinds, the sink was created with {}",
            frames.len(),
            self.kinds.len()
        );
        self.set_time(step, time)?;
        for (kind, frame) in self.kinds.iter().zip(frames) {
            // Always log the colours in the value modes (empty without values), so colours of
            // an earlier frame never carry over.
            let colours = if self.colouring != Colouring::Kind {
                let values = frame.values.unwrap_or_default();
                anyhow::ensure!(
                    frame.values.is_none() || values.len() == frame.positions.len(),
                    "{}: {} values for {} positions",
                    kind.path,
                    values.len(),
                    frame.positions.len()
                );
                Some(values.iter().map(|&v| viridis(v, range)))
            } else {
                None
            };
            if D == 3 {
                let at = frame.positions.iter().map(|p| [p[0], p[1], p[D - 1]]);
                let mut points = Points3D::new(at)
                    .with_radii([radius])
                    .with_class_ids([kind.class_id]);
                if let Some(c) = colours {
                    points = points.with_colors(c);
                }
                self.rec.log(kind.path.clone(), &points)?;
            } else {
                let at = frame.positions.iter().map(|p| [p[0], p[1]]);
                let mut points = Points2D::new(at)
                    .with_radii([radius])
                    .with_class_ids([kind.class_id]);
                if let Some(c) = colours {
                    points = points.with_colors(c);
                }
                self.rec.log(kind.path.clone(), &points)?;
            }
        }
        Ok(())
    }

    /// Diagnostics at this step: each (name, value) as a `Scalars` at `diagnostics/<name>`;
    /// NaN and infinite values are skipped.
    pub fn log_diagnostics(
        &self,
        step: u64,
        time: f64,
        values: &[(&str, f64)],
    ) -> anyhow::Result<()> {
        self.set_time(step, time)?;
        for &(name, value) in values.iter().filter(|(_, v)| v.is_finite()) {
            self.rec
                .log(diagnostic_path(name), &Scalars::single(value))?;
        }
        Ok(())
    }

    /// Flushes and closes (the `.rrd` footer is written). Dropping the sink closes it too, but
    /// reports no errors.
    pub fn close(self) -> anyhow::Result<()> {
        self.rec
            .flush_blocking()
            .context("flushing the Rerun stream")?;
        // Dropping the last handle shuts the sinks down; the file sink writes its footer.
        drop(self);
        Ok(())
    }

    /// Sets both timelines of this thread's time context.
    fn set_time(&self, step: u64, time: f64) -> anyhow::Result<()> {
        let step = i64::try_from(step).context("step does not fit the step timeline")?;
        self.rec.set_time_sequence(STEP_TIMELINE, step);
        self.rec.set_duration_secs(TIME_TIMELINE, time);
        Ok(())
    }
}

/// The entity path `diagnostics/<name>`; `name` is one path part even if it contains `/`.
fn diagnostic_path(name: &str) -> EntityPath {
    entity_path!("diagnostics", name)
}

/// Parses a `rerun+http://host:port/proxy` URL.
fn proxy_uri(url: &str) -> anyhow::Result<rerun::external::re_uri::ProxyUri> {
    match url.parse::<RedapUri>() {
        Ok(RedapUri::Proxy(uri)) => Ok(uri),
        Ok(_) => anyhow::bail!("{url} is not a Rerun proxy URL (rerun+http://host:port/proxy)"),
        Err(err) => Err(err).with_context(|| format!("parsing Rerun URL {url}")),
    }
}

/// The layout: the particle view (2-D or 3-D, after `dim`; and the configuration in a tab)
/// beside the diagnostics.
fn default_blueprint(diagnostics: &[&str], dim: usize) -> Blueprint {
    let contents = ["+ /particles/**", "+ /boundary"];
    let view: ContainerLike = if dim == 3 {
        Spatial3DView::new("particles")
            .with_origin("/")
            .with_contents(contents)
            .into()
    } else {
        Spatial2DView::new("particles")
            .with_origin("/")
            .with_contents(contents)
            .into()
    };
    let particles = Tabs::new([
        view,
        TextDocumentView::new("config")
            .with_origin("/config")
            .into(),
    ]);
    let root: ContainerLike = if diagnostics.is_empty() {
        particles.into()
    } else {
        let series = diagnostics.iter().map(|name| {
            TimeSeriesView::new(*name)
                .with_origin(diagnostic_path(name))
                .into()
        });
        Horizontal::new([particles.into(), Vertical::new(series).into()])
            .with_column_shares([2.0, 1.0])
            .into()
    };
    Blueprint::new(root)
        .with_auto_layout(false)
        .with_auto_views(false)
}

/// Maps `value` to a viridis colour, `range.0` to dark purple and `range.1` to yellow.
fn viridis(value: f32, range: (f32, f32)) -> Color {
    let (lo, hi) = range;
    if !value.is_finite() {
        return Color::from(Rgba32::from(INVALID_COLOR));
    }
    let t = if hi > lo {
        (value - lo) / (hi - lo)
    } else {
        0.5
    };
    let x = t.clamp(0.0, 1.0) * (VIRIDIS.len() - 1) as f32;
    let i = (x.floor() as usize).min(VIRIDIS.len() - 2);
    let f = x - i as f32;
    let [a, b] = [VIRIDIS[i], VIRIDIS[i + 1]];
    let mix = |c: usize| (f32::from(a[c]) + f * (f32::from(b[c]) - f32::from(a[c]))).round() as u8;
    Color::from_rgb(mix(0), mix(1), mix(2))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn viridis_ends_clamps_and_marks_invalid() {
        assert_eq!(viridis(0.0, (0.0, 1.0)), Color::from_rgb(68, 1, 84));
        assert_eq!(viridis(1.0, (0.0, 1.0)), Color::from_rgb(253, 231, 37));
        assert_eq!(viridis(-5.0, (0.0, 1.0)), viridis(0.0, (0.0, 1.0)));
        assert_eq!(viridis(0.5, (0.0, 1.0)), Color::from_rgb(33, 144, 141));
        assert_eq!(
            viridis(f32::NAN, (0.0, 1.0)),
            Color::from(Rgba32::from(INVALID_COLOR))
        );
        // A degenerate range maps everything to the middle.
        assert_eq!(viridis(3.0, (1.0, 1.0)), viridis(0.5, (0.0, 1.0)));
    }

    #[test]
    fn diagnostic_names_are_one_path_part() {
        assert_eq!(diagnostic_path("a/b").len(), 2);
        assert!(proxy_uri(DEFAULT_URL).is_ok());
        assert!(proxy_uri("http://example.com").is_err());
    }
}
