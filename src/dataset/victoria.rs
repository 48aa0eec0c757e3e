//! The Victoria Park data set (University of Sydney, Guivant & Nebot): a
//! utility vehicle driven for about 26 minutes through a park, trees as
//! landmarks, GPS as the only ground truth.
//!
//! Three whitespace-separated text files on one time base (seconds):
//!
//! | file | columns |
//! |---|---|
//! | `inputs.dat` | t, speed \[m/s, rear-left wheel encoder\], steering \[rad, + = left\] |
//! | `measurements.dat` | t, range \[m\], bearing \[rad, 0..π in the laser frame, π/2 ahead\], trunk diameter \[m\] |
//! | `gps.dat` | t, x \[m\], y \[m\] |
//!
//! [`VictoriaPark::load`] reads them (errors name the file, line, column and
//! text at fault); [`VictoriaPark::to_slam_log`] turns them into the generic
//! [`SlamLog`] that the simulator also produces, so every filter runs on it
//! unchanged.

use std::f64::consts::FRAC_PI_2;
use std::path::Path;
use std::sync::Arc;

use nalgebra::{Matrix2, Vector2};
use serde::{Deserialize, Serialize};

use super::table;
use crate::num::wrap_angle;
use crate::slam::association::Association;
use crate::slam::log::{Event, Fix, Measurement, SlamLog};
use crate::slam::simulation::ackermann::Ackermann;
use crate::slam::simulation::vehicle::{Control, Pose};
use crate::{Error, Result};

/// One odometry reading (`inputs.dat`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Odometry {
    /// Time \[s\].
    pub t: f64,
    /// Speed measured by the rear-left wheel encoder \[m/s\] (v_e).
    pub speed: f64,
    /// Steering angle \[rad\], positive for a left turn (α).
    pub steering: f64,
}

/// One tree detected by the laser (`measurements.dat`); the detections of
/// one scan share their time stamp.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Detection {
    /// Time of the scan \[s\].
    pub t: f64,
    /// Range to the trunk centre \[m\].
    pub range: f64,
    /// Bearing in the laser frame \[rad\]: 0 = the vehicle's right, π/2 =
    /// straight ahead, π = its left.
    pub bearing: f64,
    /// Trunk diameter \[m\].
    pub diameter: f64,
}

/// One GPS fix (`gps.dat`) in the data set's local frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GpsFix {
    /// Time \[s\].
    pub t: f64,
    /// x \[m\].
    pub x: f64,
    /// y \[m\].
    pub y: f64,
}

/// The three files of the data set, parsed.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct VictoriaPark {
    /// Odometry, in file order (time non-decreasing).
    pub odometry: Vec<Odometry>,
    /// Tree detections, in file order (time non-decreasing).
    pub detections: Vec<Detection>,
    /// GPS fixes, in file order (time non-decreasing).
    pub gps: Vec<GpsFix>,
}

/// File names inside the data set's directory.
pub const INPUTS: &str = "inputs.dat";
/// File of the tree detections.
pub const MEASUREMENTS: &str = "measurements.dat";
/// File of the GPS fixes.
pub const GPS: &str = "gps.dat";

/// How much earlier than the others a file may start or end, at least (s):
/// the sensors start and stop within a second or so of each other, and a
/// file may always fall silent for as long as its own longest gap between
/// rows (GPS drop-outs), so the allowance is the larger of the two.
pub const SPAN_SLACK_S: f64 = 2.0;

impl VictoriaPark {
    /// Reads `inputs.dat`, `measurements.dat` and `gps.dat` from `dir`, and
    /// checks that they cover the same time span: a file (say a
    /// `measurements.dat` cut at a line boundary) that starts later or ends
    /// earlier than the others by more than its own longest gap between rows
    /// (and [`SPAN_SLACK_S`]) is an error naming it, where it ends and which
    /// file goes on.
    pub fn load(dir: &Path) -> Result<Self> {
        if !dir.is_dir() && dir.exists() {
            return Err(Error::file(
                dir.display().to_string(),
                "is not a directory (expected the directory with inputs.dat, measurements.dat and gps.dat)",
            ));
        }
        let vp = VictoriaPark {
            odometry: read_inputs(&dir.join(INPUTS))?,
            detections: read_measurements(&dir.join(MEASUREMENTS))?,
            gps: read_gps(&dir.join(GPS))?,
        };
        vp.check_spans(dir)?;
        Ok(vp)
    }

    /// See [`VictoriaPark::load`].
    fn check_spans(&self, dir: &Path) -> Result<()> {
        let spans = [
            (INPUTS, Span::of(self.odometry.iter().map(|o| o.t))),
            (MEASUREMENTS, Span::of(self.detections.iter().map(|d| d.t))),
            (GPS, Span::of(self.gps.iter().map(|g| g.t))),
        ];
        let (last_name, last) =
            spans
                .iter()
                .map(|(n, s)| (*n, s.last))
                .fold(
                    (INPUTS, f64::NEG_INFINITY),
                    |a, b| if b.1 > a.1 { b } else { a },
                );
        let (first_name, first) =
            spans
                .iter()
                .map(|(n, s)| (*n, s.first))
                .fold(
                    (INPUTS, f64::INFINITY),
                    |a, b| if b.1 < a.1 { b } else { a },
                );
        for (name, s) in &spans {
            let allowed = s.longest_gap.max(SPAN_SLACK_S);
            let cut = |what: String| {
                Error::file(
                    dir.join(name).display().to_string(),
                    format!(
                        "{what}; that is longer than this file's longest gap between rows \
                         ({:.3} s), so it looks cut short: the three files must cover the same time span",
                        s.longest_gap
                    ),
                )
            };
            if last - s.last > allowed {
                return Err(cut(format!(
                    "ends early: its last row (row {}) is at t = {} s, {:.3} s before {last_name} ends (t = {last} s)",
                    s.rows,
                    s.last,
                    last - s.last
                )));
            }
            if s.first - first > allowed {
                return Err(cut(format!(
                    "starts late: its first row is at t = {} s, {:.3} s after {first_name} starts (t = {first} s)",
                    s.first,
                    s.first - first
                )));
            }
        }
        Ok(())
    }

    /// Number of laser scans (groups of detections sharing a time stamp).
    pub fn scans(&self) -> usize {
        let mut n = 0;
        let mut last = None;
        for d in &self.detections {
            if last != Some(d.t) {
                n += 1;
                last = Some(d.t);
            }
        }
        n
    }
}

/// The time span of one file.
struct Span {
    first: f64,
    last: f64,
    longest_gap: f64,
    rows: usize,
}

impl Span {
    /// Of non-decreasing time stamps (the readers check the order).
    fn of(t: impl Iterator<Item = f64>) -> Span {
        let mut s = Span {
            first: f64::NAN,
            last: f64::NAN,
            longest_gap: 0.0,
            rows: 0,
        };
        for t in t {
            if s.rows == 0 {
                s.first = t;
            } else {
                s.longest_gap = s.longest_gap.max(t - s.last);
            }
            s.last = t;
            s.rows += 1;
        }
        s
    }
}

fn bad(path: &Path, line: usize, reason: String) -> Error {
    Error::file(path.display().to_string(), format!("line {line}: {reason}"))
}

/// Reads an odometry file (t, speed, steering).
pub fn read_inputs(path: &Path) -> Result<Vec<Odometry>> {
    let rows = table::read(path, ["t", "speed", "steering"])?;
    rows.iter()
        .map(|r| {
            let [t, speed, steering] = r.values;
            if steering.abs() >= std::f64::consts::FRAC_PI_2 {
                return Err(bad(
                    path,
                    r.line,
                    format!("column 3 (steering): {steering} rad is not within (-pi/2, pi/2)"),
                ));
            }
            Ok(Odometry { t, speed, steering })
        })
        .collect()
}

/// Reads a detection file (t, range, bearing, diameter).
pub fn read_measurements(path: &Path) -> Result<Vec<Detection>> {
    let rows = table::read(path, ["t", "range", "bearing", "diameter"])?;
    rows.iter()
        .map(|r| {
            let [t, range, bearing, diameter] = r.values;
            if range <= 0.0 {
                return Err(bad(
                    path,
                    r.line,
                    format!("column 2 (range): {range} m is not positive"),
                ));
            }
            if !(0.0..=std::f64::consts::PI).contains(&bearing) {
                return Err(bad(
                    path,
                    r.line,
                    format!("column 3 (bearing): {bearing} rad is not within the laser's 0..pi"),
                ));
            }
            if diameter < 0.0 {
                return Err(bad(
                    path,
                    r.line,
                    format!("column 4 (diameter): {diameter} m is negative"),
                ));
            }
            Ok(Detection {
                t,
                range,
                bearing,
                diameter,
            })
        })
        .collect()
}

/// Reads a GPS file (t, x, y).
pub fn read_gps(path: &Path) -> Result<Vec<GpsFix>> {
    let rows = table::read(path, ["t", "x", "y"])?;
    Ok(rows
        .iter()
        .map(|r| GpsFix {
            t: r.values[0],
            x: r.values[1],
            y: r.values[2],
        })
        .collect())
}

/// The unknown data association used on this data set (the same for every
/// filter): [`Association::Unknown`] with
///
/// - `gate = 9.21` (χ²₂ 0.99): a detection is associated with a mapped tree
///   when its Mahalanobis² to it is below this;
/// - `new_landmark = 50` (~7σ): a detection farther than this from every
///   mapped tree starts a new one; in between it is ambiguous (trees grow in
///   clumps a few metres apart) and is ignored;
/// - `min_observations = 2` within `prune_after = 10` scans (~2 s at the
///   laser's 4.7 Hz): a tree stays in view for many scans while the vehicle
///   passes it, so a real one is re-detected within 2 s; one-off detections
///   (people, bushes, clutter) are removed;
/// - `max_misses = 8` with `sensor_range = 30 m`: a tree predicted within
///   27 m (90 %) and ±80° but not detected at 8 consecutive scans (~1.7 s)
///   is removed. 30 m, not the 70 m gate, because the detections thin out
///   beyond it (their count per 5-m bin peaks at 20–30 m and halves by
///   35–40 m): farther trees are often occluded by nearer ones, and
///   counting those as misses deletes real trees, which then come back as
///   duplicates and the loops never close.
///
/// ```
/// let a = metapf::dataset::victoria::association();
/// a.validate()?;
/// # Ok::<(), metapf::Error>(())
/// ```
pub fn association() -> Association {
    Association::Unknown {
        gate: 9.21,
        new_landmark: 50.0,
        min_observations: 2,
        prune_after: 10,
        max_misses: 8,
        sensor_range: Some(30.0),
    }
}

/// How [`VictoriaPark::to_slam_log`] turns the files into a [`SlamLog`]:
/// the range gate, an optional time slice, the vehicle model and the noise
/// the filters assume.
///
/// # The noise parameters (chosen once, the same for every filter)
///
/// - `sigma_v = 0.5 m/s`: the encoder measures one rear wheel on grass and
///   gravel; wheel slip and the rigid-body Ackermann assumption make the
///   effective speed error far larger than the encoder's resolution. 0.5 m/s
///   is ~15 % of the typical 3 m/s.
/// - `sigma_g = 3°`: the steering potentiometer is read well, but tyre
///   side-slip in turns and the model's neglect of it show up as a steering
///   error; 3° covers that without letting the heading wander freely.
/// - `sigma_r = 1 m`: the range is to the trunk centre estimated from a laser
///   cluster; trunks are 0.1–1.5 m across and not round, so the centre is
///   uncertain by a good fraction of a metre.
/// - `sigma_b = 2°`: the laser's angular resolution is 0.5°, but the centre
///   of a wide trunk seen at 5–20 m spans several degrees, and the
///   odometry-laser timing is not exact.
///
/// These are deliberately on the generous side: with unknown association a
/// too-small `R` makes re-observations of a tree fail the gate and spawn
/// duplicates, a too-small `Q` makes the particles collapse before a loop
/// closes. (`gps_spike_speed` touches only the truth, not the filters.)
///
/// ```
/// use metapf::dataset::victoria::LogConfig;
/// let cfg = LogConfig { seconds: Some(60.0), ..LogConfig::default() };
/// assert!(cfg.validate().is_ok());
/// let bad = LogConfig { range_min: 80.0, ..LogConfig::default() };
/// assert!(bad.validate().is_err());
/// ```
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LogConfig {
    /// Detections closer than this are dropped \[m\] (default 5).
    pub range_min: f64,
    /// Detections farther than this are dropped \[m\] (default 70).
    pub range_max: f64,
    /// Keep only data up to this time \[s\] on the files' time base (which
    /// starts at the first GPS record): "the first S seconds". `None` = all.
    pub seconds: Option<f64>,
    /// Speed noise σ the filters assume \[m/s\] (`Q = diag(σ_v², σ_g²)`).
    pub sigma_v: f64,
    /// Steering noise σ \[rad\].
    pub sigma_g: f64,
    /// Range noise σ \[m\] (`R = diag(σ_r², σ_b²)`).
    pub sigma_r: f64,
    /// Bearing noise σ \[rad\].
    pub sigma_b: f64,
    /// The vehicle model (default [`Ackermann::victoria_park`]).
    pub vehicle: Ackermann,
    /// GPS spike rejection \[m/s\] (default 20): a fix is dropped from the
    /// truth when the speed implied from the previous fix to it *and* from
    /// it to the next both exceed this (a jump away and back, which the
    /// vehicle, at most ~7 m/s by its odometry, cannot make; the data set's
    /// GPS was failing). `None` keeps every fix.
    pub gps_spike_speed: Option<f64>,
}

impl Default for LogConfig {
    fn default() -> Self {
        LogConfig {
            range_min: 5.0,
            range_max: 70.0,
            seconds: None,
            sigma_v: 0.5,
            sigma_g: 3f64.to_radians(),
            sigma_r: 1.0,
            sigma_b: 2f64.to_radians(),
            vehicle: Ackermann::victoria_park(),
            gps_spike_speed: Some(20.0),
        }
    }
}

impl LogConfig {
    /// Checks every field: finite positive noise, `0 ≤ range_min <
    /// range_max`, a positive slice length.
    pub fn validate(&self) -> Result<()> {
        for (name, v) in [
            ("sigma_v", self.sigma_v),
            ("sigma_g", self.sigma_g),
            ("sigma_r", self.sigma_r),
            ("sigma_b", self.sigma_b),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return Err(Error::config(
                    name,
                    format!("must be finite and > 0, got {v}"),
                ));
            }
        }
        if !(self.range_min.is_finite() && self.range_min >= 0.0) {
            return Err(Error::config(
                "range_min",
                format!("must be finite and >= 0, got {}", self.range_min),
            ));
        }
        if !(self.range_max.is_finite() && self.range_max > self.range_min) {
            return Err(Error::config(
                "range_max",
                format!(
                    "must be finite and > range_min = {}, got {}",
                    self.range_min, self.range_max
                ),
            ));
        }
        if let Some(s) = self.seconds
            && !(s.is_finite() && s > 0.0)
        {
            return Err(Error::config(
                "seconds",
                format!("must be finite and > 0, got {s}"),
            ));
        }
        if let Some(s) = self.gps_spike_speed
            && !(s.is_finite() && s > 0.0)
        {
            return Err(Error::config(
                "gps_spike_speed",
                format!("must be finite and > 0, got {s}"),
            ));
        }
        Ackermann::new(
            self.vehicle.wheelbase,
            self.vehicle.encoder_offset,
            self.vehicle.laser_ahead,
            self.vehicle.laser_side,
        )?;
        Ok(())
    }

    /// `Q = diag(σ_v², σ_g²)`.
    pub fn q(&self) -> Matrix2<f64> {
        Matrix2::new(
            self.sigma_v * self.sigma_v,
            0.0,
            0.0,
            self.sigma_g * self.sigma_g,
        )
    }

    /// `R = diag(σ_r², σ_b²)`.
    pub fn r(&self) -> Matrix2<f64> {
        Matrix2::new(
            self.sigma_r * self.sigma_r,
            0.0,
            0.0,
            self.sigma_b * self.sigma_b,
        )
    }
}

impl VictoriaPark {
    /// Converts the data set into a generic [`SlamLog`] (with the events'
    /// times beside it).
    ///
    /// - Controls: odometry reading `k` (`v_e`, `α`) is held from its time
    ///   `t_k` to the next reading's `t_{k+1}`, so `dt = t_{k+1} − t_k`. A
    ///   laser scan at time `s` inside that interval splits it into two
    ///   `Control` events with the same `u` (`s − t_k` and `t_{k+1} − s`) and
    ///   the `Observe` between them, so the filters observe from the pose at
    ///   the scan's own time. Zero-length pieces are left out.
    /// - Observations: the detections of one scan inside the range gate
    ///   become one `Observe` with `id: None`; bearings go from the laser
    ///   frame (0..π, π/2 ahead) to the vehicle frame, `b − π/2` (left
    ///   positive). A scan with nothing inside the gate is left out.
    ///   Scans before the first odometry reading are observed from the initial
    ///   pose (the vehicle stands still there); scans after the last reading
    ///   are dropped (no control covers them).
    /// - Truth: each GPS fix at or after the first event that is not a spike
    ///   ([`LogConfig::gps_spike_speed`], [`gps_spikes`]) becomes a [`Fix`]
    ///   with `after_event` = the last event at or before the fix's time
    ///   (heading `None`), in the GPS frame; fixes after the last event are
    ///   dropped.
    /// - The initial pose is the origin, heading 0: the estimate lives in a
    ///   frame of its own and is compared with the GPS after a rigid
    ///   alignment ([`crate::metrics::align`]).
    pub fn to_timed_log(&self, cfg: &LogConfig) -> Result<TimedLog> {
        cfg.validate()?;
        let until = cfg.seconds.unwrap_or(f64::INFINITY);
        let odo: Vec<&Odometry> = self.odometry.iter().filter(|o| o.t <= until).collect();
        if odo.len() < 2 {
            return Err(Error::input(
                "Victoria Park odometry",
                format!(
                    "needs at least 2 readings up to t = {until} s, found {}",
                    odo.len()
                ),
            ));
        }
        for (k, o) in odo.iter().enumerate() {
            cfg.vehicle
                .check(&Control {
                    v: o.speed,
                    g: o.steering,
                })
                .map_err(|e| {
                    Error::input(
                        format!("odometry reading {} (t = {} s)", k + 1, o.t),
                        e.to_string(),
                    )
                })?;
        }
        let t_end = odo[odo.len() - 1].t;
        let scans = self.gated_scans(cfg, t_end);

        let mut events = Vec::with_capacity(odo.len() + 2 * scans.len());
        let mut times = Vec::with_capacity(events.capacity());
        let mut next_scan = scans.iter().peekable();
        // Scans before the first reading: observed from the initial pose.
        while let Some((s, _)) = next_scan.peek()
            && *s < odo[0].t
        {
            let (s, z) = next_scan.next().expect("peeked");
            events.push(Event::Observe { z: z.clone() });
            times.push(*s);
        }
        for w in odo.windows(2) {
            let (o, t_next) = (w[0], w[1].t);
            let u = Control {
                v: o.speed,
                g: o.steering,
            };
            let mut now = o.t;
            while let Some((s, _)) = next_scan.peek()
                && *s < t_next
            {
                let (s, z) = next_scan.next().expect("peeked");
                if *s > now {
                    events.push(Event::Control { dt: s - now, u });
                    times.push(*s);
                    now = *s;
                }
                events.push(Event::Observe { z: z.clone() });
                times.push(*s);
            }
            if t_next > now {
                events.push(Event::Control {
                    dt: t_next - now,
                    u,
                });
                times.push(t_next);
            }
        }
        // Scans at exactly the last reading's time.
        for (s, z) in next_scan {
            events.push(Event::Observe { z: z.clone() });
            times.push(*s);
        }

        let mut truth = Vec::new();
        let mut truth_times = Vec::new();
        let gps: Vec<GpsFix> = self.gps.iter().filter(|g| g.t <= until).copied().collect();
        let spikes = match cfg.gps_spike_speed {
            Some(v) => gps_spikes(&gps, v),
            None => vec![false; gps.len()],
        };
        for (g, _) in gps.iter().zip(&spikes).filter(|(_, s)| !**s) {
            let after = times.partition_point(|&t| t <= g.t);
            if after == 0 || g.t > times[times.len() - 1] {
                continue;
            }
            truth.push(Fix {
                after_event: after - 1,
                xy: Vector2::new(g.x, g.y),
                heading: None,
            });
            truth_times.push(g.t);
        }

        let log = SlamLog {
            events,
            vehicle: Arc::new(cfg.vehicle),
            q: cfg.q(),
            r: cfg.r(),
            truth,
            landmarks: None,
            initial_pose: Pose::zeros(),
        };
        log.validate()?;
        Ok(TimedLog {
            log,
            times,
            truth_times,
        })
    }

    /// [`Self::to_timed_log`] without the times.
    ///
    /// ```
    /// use metapf::dataset::victoria::{Detection, GpsFix, LogConfig, Odometry, VictoriaPark};
    /// use metapf::slam::log::Event;
    /// let vp = VictoriaPark {
    ///     odometry: vec![
    ///         Odometry { t: 0.0, speed: 2.0, steering: 0.0 },
    ///         Odometry { t: 0.1, speed: 2.0, steering: 0.0 },
    ///     ],
    ///     detections: vec![
    ///         Detection { t: 0.04, range: 10.0, bearing: 1.5, diameter: 0.3 },
    ///         Detection { t: 0.04, range: 3.0, bearing: 1.0, diameter: 0.3 }, // gated out
    ///     ],
    ///     gps: vec![GpsFix { t: 0.05, x: 1.0, y: 2.0 }],
    /// };
    /// let log = vp.to_slam_log(&LogConfig::default())?;
    /// assert_eq!(log.events.len(), 3); // Control 0.04 s, Observe, Control 0.06 s
    /// let Event::Observe { z } = &log.events[1] else { panic!() };
    /// assert_eq!(z.len(), 1);
    /// assert!((z[0].bearing - (1.5 - std::f64::consts::FRAC_PI_2)).abs() < 1e-15);
    /// assert_eq!(log.truth[0].after_event, 1);
    /// # Ok::<(), metapf::Error>(())
    /// ```
    pub fn to_slam_log(&self, cfg: &LogConfig) -> Result<SlamLog> {
        Ok(self.to_timed_log(cfg)?.log)
    }

    /// The scans up to `t_end` (time, detections inside the range gate in
    /// the vehicle frame), non-empty ones only.
    fn gated_scans(&self, cfg: &LogConfig, t_end: f64) -> Vec<(f64, Vec<Measurement>)> {
        let mut scans: Vec<(f64, Vec<Measurement>)> = Vec::new();
        for d in self.detections.iter().filter(|d| d.t <= t_end) {
            if !(cfg.range_min..=cfg.range_max).contains(&d.range) {
                continue;
            }
            let m = Measurement {
                range: d.range,
                bearing: wrap_angle(d.bearing - FRAC_PI_2),
                id: None,
            };
            match scans.last_mut() {
                Some((t, z)) if *t == d.t => z.push(m),
                _ => scans.push((d.t, vec![m])),
            }
        }
        scans
    }
}

/// Flags the GPS spikes: fixes reached from the previous one and left to the
/// next one both faster than `speed` (the first and last fix are judged by
/// their one neighbour). Equal time stamps count as infinitely fast.
pub fn gps_spikes(gps: &[GpsFix], speed: f64) -> Vec<bool> {
    let fast = |a: &GpsFix, b: &GpsFix| {
        let d = ((b.x - a.x).powi(2) + (b.y - a.y).powi(2)).sqrt();
        d > speed * (b.t - a.t)
    };
    (0..gps.len())
        .map(|i| {
            let before = i.checked_sub(1).map(|j| fast(&gps[j], &gps[i]));
            let after = gps.get(i + 1).map(|n| fast(&gps[i], n));
            match (before, after) {
                (Some(b), Some(a)) => a && b,
                (Some(x), None) | (None, Some(x)) => x,
                (None, None) => false,
            }
        })
        .collect()
}

/// A [`SlamLog`] made from a recorded data set, with the time of each event
/// (the end of a control interval, the instant of a scan) and of each truth
/// fix.
#[derive(Debug, Clone)]
pub struct TimedLog {
    /// The log.
    pub log: SlamLog,
    /// Time of each event \[s\], non-decreasing, `times.len() == log.events.len()`.
    pub times: Vec<f64>,
    /// Time of each truth fix \[s\], `truth_times.len() == log.truth.len()`.
    pub truth_times: Vec<f64>,
}
