//! The compression machine: one [`Test`] in progress, consolidating, loading (fixed or
//! adaptive, with its unload-reload cycles), recording curve points, checking stability and
//! applying the stop rules; one tick is one time step and its bookkeeping.

use super::frame::{inward, stresses, wall_contact_counts, Frame, BOTTOM, LEFT, RIGHT, TOP};
use super::gauge::{LateralGauge, Meter};
use super::state::Phase;
use super::{
    snapshot, snapshot_with_forces, ChosenFrame, Controls, CurvePoint, DriverState, Event, Frames,
    Kept, Loading, Snapshot, Stop, TriaxialConfig, TriaxialResult, ADAPTIVE_CAP, ADAPT_CHANGE,
    ADAPT_EVERY, BREAK_ONSET, CHECK_EVERY, POST_PEAK_STRAIN, RAMP_STRAIN, RATIO_BURST, RATIO_LIMIT,
    REVERSAL_STRAIN, SEATING_STRESS,
};
use crate::error::{CliError, Result};
use crate::lab::{add_box_walls, build_world, set_time_step_with, LabWorld, CONTACTS_PER_DISK};
use crate::model::Model;
use crate::specimen::{Shape, Specimen};
use dem_core::measure;
use dem_core::prelude::*;

/// Most steps of consolidation before loading starts regardless.
const MAX_CONSOLIDATION: u32 = 200_000;
/// Consecutive steps within 1 % of the target that end consolidation.
const SETTLED_STEPS: u32 = 200;

/// One compression test in progress, with the law's effect `E` (by default none).
pub struct Test<R: Real, E: Effect<R> = ()> {
    w: LabWorld<R, E>,
    cfg: TriaxialConfig,
    controls: Controls,
    width: f64,
    height: f64,
    frame: Frame,
    platen_v: f64,
    dt: f64,
    ramp_steps: f64,
    reversal_steps: f64,
    steps_per_point: u64,
    unconfined: bool,
    particles: usize,
    /// Adaptive loading on (asked for, and no cycles: an unloading modulus needs the slow rate).
    adaptive: bool,
    /// The adaptive factor's largest change per step.
    factor_step: f64,
    /// Bonds broken in loading that mark the onset of cracking.
    onset_bonds: usize,
    /// Per-disk force sums of the mechanical ratio's reading (scratch, not state).
    unbalanced: Vec<[f64; 2]>,
    st: DriverState,
}

fn rectangle(spec: &Specimen) -> Result<(f64, f64)> {
    let Shape::Rectangle { width, height } = spec.shape else {
        return Err(CliError::Input(
            "a compression test needs a rectangular specimen (this one is an annulus)".into(),
        ));
    };
    Ok((width * 1e-3, height * 1e-3))
}

impl<R: Real, E: EffectSet<R>> Test<R, E> {
    /// Builds the world from the specimen and sets up the machine, ready for the first tick.
    pub fn new(
        spec: &Specimen,
        model: &Model,
        cfg: &TriaxialConfig,
        controls: Controls,
    ) -> Result<Self> {
        let (width, height) = rectangle(spec)?;
        let mut w = build_world::<R, E>(spec, model, cfg.threads, cfg.seed)?;
        let bonds = measure::bonds(&w).intact;
        add_box_walls(&mut w, width, height, model.wall_params::<R>(0.0))?;
        set_time_step_with(&mut w, model, controls.dt_safety)?;
        let energy0 = measure::energy(&w).total();
        let st = DriverState {
            phase: Phase::Consolidating {
                iterations: 0,
                settled: 0,
            },
            integral: [0.0; 4],
            bonds,
            consolidation_steps: 0,
            gauge: None,
            w0: 0.0,
            h0: 0.0,
            curve: Vec::new(),
            // Candidates at first at every curve point, so a short run still has N of them.
            frames: Frames::new(cfg.snapshots, cfg.output_every),
            peak_snapshot: None,
            peak_q: f64::MIN,
            peak_strain: 0.0,
            meter: Meter::default(),
            energy0,
            work: 0.0,
            wall_last: [[0.0; 4]; 4],
            checked_step: 0,
            cycles_begun: 0,
            direction: 1.0,
            factor: 1.0,
            factor_target: 1.0,
            advance: 0.0,
            broken_at_start: 0,
            cracking: false,
            ratio: 0.0,
        };
        Ok(Self::assemble(w, spec, model, cfg, controls, st))
    }

    /// Rebuilds a test from a checkpoint: the world's state ([`crate::state::world_bytes`])
    /// and the driver's. `spec`, `model`, `cfg` and `controls` must be the original ones.
    pub fn resume(
        spec: &Specimen,
        model: &Model,
        cfg: &TriaxialConfig,
        controls: Controls,
        world: &[u8],
        st: DriverState,
    ) -> Result<Self> {
        rectangle(spec)?;
        let n = spec.disks.len();
        let wc = WorldConfig::new(R::of(1e-9), R::ZERO);
        let mut w = LabWorld::<R, E>::new(wc, model.law::<R, E>(), n, CONTACTS_PER_DISK * n)?;
        w.parallel = cfg.threads > 1;
        crate::state::restore_world(&mut w, world)?;
        if w.disks().len() != n || w.walls().len() != 4 {
            return Err(CliError::Input(format!(
                "checkpoint world holds {} disks and {} walls, the specimen {n} disks and a box of 4",
                w.disks().len(),
                w.walls().len()
            )));
        }
        Ok(Self::assemble(w, spec, model, cfg, controls, st))
    }

    fn assemble(
        w: LabWorld<R, E>,
        spec: &Specimen,
        model: &Model,
        cfg: &TriaxialConfig,
        controls: Controls,
        st: DriverState,
    ) -> Self {
        let (width, height) = rectangle(spec).expect("checked by the caller");
        let dt = w.config.dt.f64();
        let platen_v = cfg.strain_rate * height / 2.0;
        let frame = Frame {
            kn: model.wall_params::<R>(0.0).kn.f64(),
            vmax: (10.0 * platen_v).max(0.05),
        };
        let ramp_steps = (2.0 * RAMP_STRAIN / (cfg.strain_rate * dt)).max(1.0);
        Test {
            adaptive: cfg.loading == Loading::Adaptive && cfg.cycles.count == 0,
            factor_step: (ADAPTIVE_CAP - 1.0) / (ADAPT_CHANGE * ramp_steps),
            onset_bonds: ((BREAK_ONSET * st.bonds as f64).ceil() as usize).max(1),
            unbalanced: Vec::new(),
            cfg: *cfg,
            controls,
            width,
            height,
            frame,
            platen_v,
            dt,
            ramp_steps,
            reversal_steps: (2.0 * REVERSAL_STRAIN / (cfg.strain_rate * dt)).max(1.0),
            steps_per_point: ((cfg.output_every / (cfg.strain_rate * dt)).ceil() as u64).max(1),
            unconfined: cfg.confining == 0.0,
            particles: spec.disks.len(),
            w,
            st,
        }
    }

    /// The world (for checkpoints and measurements).
    pub fn world(&self) -> &LabWorld<R, E> {
        &self.w
    }

    /// The driver's state (for checkpoints).
    pub fn state(&self) -> &DriverState {
        &self.st
    }

    /// Steps taken.
    pub fn steps(&self) -> u64 {
        self.w.steps()
    }

    /// The last curve point recorded.
    pub fn last_point(&self) -> Option<&CurvePoint> {
        self.st.curve.last()
    }

    /// Whether the run has ended (a stop rule, or an instability).
    pub fn done(&self) -> bool {
        matches!(self.st.phase, Phase::Done(_) | Phase::Unstable(_))
    }

    /// The time step, s.
    pub fn dt(&self) -> f64 {
        self.dt
    }

    /// One step of the test and its bookkeeping. An instability is an [`CliError::Unstable`]
    /// naming the step, the likely cause and the fix; the curve so far stays valid.
    pub fn tick(&mut self, events: &mut impl FnMut(Event)) -> Result<()> {
        match self.st.phase.clone() {
            Phase::Consolidating {
                iterations,
                settled,
            } => self.consolidate(iterations, settled),
            Phase::Loading | Phase::Unloading { .. } | Phase::Reloading { .. } => self.load(events),
            Phase::Done(_) => Ok(()),
            Phase::Unstable(m) => Err(CliError::Unstable(m)),
        }
    }

    /// Steps the world once and books the walls' work on the disks for the step before it
    /// (see [`wall_work`]), the step's force and velocity kept for the next.
    fn step_world(&mut self) -> Result<()> {
        self.w.step()?;
        for (wall, last) in self.w.walls().iter().zip(self.st.wall_last.iter_mut()) {
            let now = [
                wall.force.x().f64(),
                wall.force.y().f64(),
                wall.vel.x().f64(),
                wall.vel.y().f64(),
            ];
            self.st.work += wall_work(*last, now, self.dt);
            *last = now;
        }
        if self.w.steps().is_multiple_of(CHECK_EVERY) {
            self.check()?;
        }
        Ok(())
    }

    fn consolidate(&mut self, iterations: u32, settled: u32) -> Result<()> {
        let iso = self.cfg.confining.max(SEATING_STRESS);
        let n = wall_contact_counts(&self.w);
        for (k, &contacts) in n.iter().enumerate() {
            let v = self
                .frame
                .servo(&mut self.st.integral, &self.w, k, iso, contacts, self.dt);
            self.w.walls_mut()[k].vel = inward::<R>(k, v);
        }
        self.step_world()?;
        let (s1, s3, _, _) = stresses(&self.w);
        if !(s1.is_finite() && s3.is_finite()) {
            return Err(self.unstable(crate::lab::Symptom::Divergence(
                "a non-finite wall stress during consolidation".into(),
            )));
        }
        let ok = (s1 - iso).abs() <= 0.01 * iso && (s3 - iso).abs() <= 0.01 * iso;
        let settled = if ok { settled + 1 } else { 0 };
        let iterations = iterations + 1;
        if settled >= SETTLED_STEPS || iterations >= MAX_CONSOLIDATION {
            self.start_loading();
        } else {
            self.st.phase = Phase::Consolidating {
                iterations,
                settled,
            };
        }
        Ok(())
    }

    fn start_loading(&mut self) {
        let w = &mut self.w;
        self.st.consolidation_steps = w.steps();
        if self.unconfined {
            // A UCS specimen stands free: the side walls step far away and are not servoed again.
            let far = 10.0 * self.width;
            w.walls_mut()[LEFT].translate(point::<R>(-far, 0.0));
            w.walls_mut()[RIGHT].translate(point::<R>(far, 0.0));
            for k in [LEFT, RIGHT] {
                w.walls_mut()[k].vel = point::<R>(0.0, 0.0);
            }
        }
        self.st.gauge = Some(LateralGauge::new(w, self.height));
        let (_, _, w0, h0) = stresses(w);
        self.st.w0 = w0;
        self.st.h0 = h0;
        self.st.meter = Meter::default();
        let (s1, s3, wdt, hgt) = stresses(w);
        self.st.meter.add(s1, s3, (h0 - hgt) / h0, wdt);
        let t = measure::bonds(w);
        self.st.broken_at_start = t.tension + t.shear;
        self.st.phase = Phase::Loading;
    }

    fn load(&mut self, events: &mut impl FnMut(Event)) -> Result<()> {
        let spp = self.steps_per_point as f64;
        if self.st.curve.is_empty() || self.st.advance >= spp {
            // The remainder carries over, so adaptive points stay `output_every` apart on
            // average and fixed ones (whole steps) land on every `steps_per_point`-th step.
            self.st.advance = (self.st.advance - spp).max(0.0);
            if let Some(stop) = self.record(events)? {
                self.st.phase = Phase::Done(stop);
                return Ok(());
            }
        }
        let n = wall_contact_counts(&self.w);
        // The platens accelerate smoothly: a sudden start sends a stress wave of rho c v
        // through the specimen that a quasi-static test must not see.
        let ramp =
            ((self.w.steps() - self.st.consolidation_steps) as f64 / self.ramp_steps).min(1.0);
        // A reversal is a ramp too: the direction factor moves at most 2 / reversal_steps.
        let target = match self.st.phase {
            Phase::Unloading { .. } => -1.0,
            _ => 1.0,
        };
        if self.st.direction != target {
            let d = 2.0 / self.reversal_steps;
            self.st.direction =
                (self.st.direction + (target - self.st.direction).clamp(-d, d)).clamp(-1.0, 1.0);
        }
        if self.adaptive {
            self.adapt(ramp);
        }
        let ramp = ramp * self.st.direction * self.st.factor;
        let w = &mut self.w;
        w.walls_mut()[BOTTOM].vel = inward::<R>(BOTTOM, self.platen_v * ramp);
        w.walls_mut()[TOP].vel = inward::<R>(TOP, self.platen_v * ramp);
        if !self.unconfined {
            for k in [LEFT, RIGHT] {
                let v = self.frame.servo(
                    &mut self.st.integral,
                    &self.w,
                    k,
                    self.cfg.confining,
                    n[k],
                    self.dt,
                );
                self.w.walls_mut()[k].vel = inward::<R>(k, v);
            }
        }
        self.step_world()?;
        let (s1, s3, wdt, hgt) = stresses(&self.w);
        let h0 = self.st.h0;
        self.st.meter.add(s1, s3, (h0 - hgt) / h0, wdt);
        self.st.advance += self.st.factor;
        Ok(())
    }

    /// The adaptive loading's control, before a step: every [`ADAPT_EVERY`] steps it reads the
    /// signals and sets the target factor: 1 once cracking has begun or during a dynamic burst
    /// (mechanical ratio above [`RATIO_BURST`] x [`RATIO_LIMIT`]); the present factor while the
    /// ratio is above [`RATIO_LIMIT`]; [`ADAPTIVE_CAP`] otherwise. Every step the factor moves
    /// towards it by at most `factor_step`. It stays 1 during the start ramp.
    fn adapt(&mut self, ramp: f64) {
        let since_start = self.w.steps() - self.st.consolidation_steps;
        if since_start.is_multiple_of(ADAPT_EVERY) {
            let t = measure::bonds(&self.w);
            let broken = t.tension + t.shear;
            if broken >= self.st.broken_at_start + self.onset_bonds {
                self.st.cracking = true;
            }
            self.st.ratio = self.mechanical_ratio();
            let ratio = self.st.ratio;
            // Quasi-static once cracking has begun, during the start ramp, and in a dynamic
            // burst; holding while out of balance (a change of speed is itself out of balance:
            // every grain accelerates); otherwise towards the cap.
            let slow = self.st.cracking || ramp < 1.0 || ratio > RATIO_BURST * RATIO_LIMIT;
            self.st.factor_target = if slow {
                1.0
            } else if ratio > RATIO_LIMIT {
                self.st.factor
            } else {
                ADAPTIVE_CAP
            };
        }
        let d = self.st.factor_target - self.st.factor;
        self.st.factor = (self.st.factor + d.clamp(-self.factor_step, self.factor_step))
            .clamp(1.0, ADAPTIVE_CAP);
    }

    /// PFC's mechanical ratio: the mean unbalanced force on the disks over the mean contact
    /// force (disk-disk and disk-wall), from the forces of the last step. 0 without contacts.
    /// Summed serially in contact order, so it has the same bits on any thread count.
    fn mechanical_ratio(&mut self) -> f64 {
        let disks = self.w.disks();
        self.unbalanced.clear();
        self.unbalanced.extend(
            disks
                .iter()
                .map(|d| [d.applied.x().f64(), d.applied.y().f64()]),
        );
        let (mut sum_f, mut nf) = (0.0, 0usize);
        for (c, o) in self.w.contacts().iter().zip(self.w.interactions()) {
            let (fx, fy) = (o.force.x().f64(), o.force.y().f64());
            if fx == 0.0 && fy == 0.0 {
                continue;
            }
            let (i, j) = (c.i as usize, c.j as usize);
            self.unbalanced[i][0] += fx;
            self.unbalanced[i][1] += fy;
            self.unbalanced[j][0] -= fx;
            self.unbalanced[j][1] -= fy;
            sum_f += fx.hypot(fy);
            nf += 1;
        }
        for wc in self.w.wall_contacts() {
            let (fx, fy) = (wc.force.x().f64(), wc.force.y().f64());
            if fx == 0.0 && fy == 0.0 {
                continue;
            }
            self.unbalanced[wc.i as usize][0] += fx;
            self.unbalanced[wc.i as usize][1] += fy;
            sum_f += fx.hypot(fy);
            nf += 1;
        }
        let (mut sum_u, mut nd) = (0.0, 0usize);
        for (u, d) in self.unbalanced.iter().zip(disks) {
            if d.inv_mass > R::ZERO {
                sum_u += u[0].hypot(u[1]);
                nd += 1;
            }
        }
        if nf == 0 || nd == 0 || sum_f == 0.0 {
            return 0.0;
        }
        (sum_u / nd as f64) / (sum_f / nf as f64)
    }

    /// A snapshot of the world now: with the contact forces when `--snapshots` asked for
    /// VTK frames (which show them), without otherwise (a crack picture needs none).
    fn snapshot_now(&self, strain: f64) -> Snapshot {
        if self.cfg.snapshots > 0 {
            snapshot_with_forces(&self.w, strain)
        } else {
            snapshot(&self.w, strain)
        }
    }

    /// Records a curve point; returns the stop rule that ends the run, if one does.
    fn record(&mut self, events: &mut impl FnMut(Event)) -> Result<Option<Stop>> {
        // Each point is the mean over the steps since the last one (a gauge's averaging
        // window), so that one step's rattle at a failure event does not stand for the curve.
        let m = std::mem::take(&mut self.st.meter);
        let k = m.count.max(1) as f64;
        let (s1, s3, ea) = (m.s1 / k, m.s3 / k, m.ea / k);
        let wdt = m.width / k;
        let (width, w0) = (self.width, self.st.w0);
        // Confined, the side walls are the specimen's sides; unconfined, a gauge over the
        // middle half of the specimen reads the lateral strain from the disks themselves.
        let el = match (&self.st.gauge, self.unconfined) {
            (Some(g), true) => g.strain(&self.w),
            _ => (w0 - wdt) / w0,
        };
        let s3 = if self.unconfined { 0.0 } else { s3 };
        let s1 = if self.unconfined {
            s1 * wdt / width
        } else {
            s1
        };
        let ev = 1.0 - (1.0 - ea) * (1.0 - el);
        if !(s1.is_finite() && s3.is_finite() && ea.is_finite() && el.is_finite()) {
            return Err(self.unstable(crate::lab::Symptom::Divergence(
                "a non-finite stress or strain".into(),
            )));
        }
        // No point enters the curve unless the state it comes from passes the check.
        self.check()?;
        let t = measure::bonds(&self.w);
        let p = CurvePoint {
            axial_strain: ea,
            lateral_strain: el,
            volumetric_strain: ev,
            sigma1: s1,
            sigma3: s3,
            broken_tension: t.tension,
            broken_shear: t.shear,
        };
        self.st.curve.push(p);
        events(Event::Point(ea, self.cfg.max_strain, p.q()));
        // A cycle's branches are not the envelope: they set no peak and stop nothing.
        match self.st.phase {
            Phase::Unloading { from } => {
                if ea <= from - self.cfg.cycles.unload_by {
                    self.st.phase = Phase::Reloading { to: from };
                }
                return Ok(None);
            }
            Phase::Reloading { to } => {
                if ea >= to {
                    self.st.phase = Phase::Loading;
                }
                return Ok(None);
            }
            _ => {}
        }
        if let Some(&at) = self.cfg.cycles.starts().get(self.st.cycles_begun) {
            if ea >= at {
                self.st.phase = Phase::Unloading { from: ea };
                self.st.cycles_begun += 1;
            }
        }
        if p.q() > self.st.peak_q {
            self.st.peak_q = p.q();
            self.st.peak_strain = ea;
            // Held until a higher q replaces it: the peak is only known at the end.
            self.st.peak_snapshot = Some(self.snapshot_now(ea));
        }
        if let Some((id, dropped)) = self.st.frames.offer(ea, self.w.time()) {
            events(Event::Snapshot(id as usize, self.snapshot_now(ea)));
            for d in dropped {
                events(Event::DropSnapshot(d as usize));
            }
        }
        if ea >= self.cfg.max_strain {
            return Ok(Some(Stop::MaxStrain));
        }
        // A peak counts once the curve has stayed below it for POST_PEAK_STRAIN of axial
        // strain: at the start of loading q is noise around 0 and must not look like a fall.
        let (peak_q, peak_strain) = (self.st.peak_q, self.st.peak_strain);
        let confirmed = ea >= peak_strain + POST_PEAK_STRAIN && peak_q > 0.0;
        if confirmed && self.controls.stop_at_peak {
            return Ok(Some(Stop::Peak));
        }
        let past_peak = self.controls.post_peak_stop && confirmed;
        if past_peak && p.q() < 0.3 * peak_q {
            return Ok(Some(Stop::Fell));
        }
        if past_peak && ea >= 2.0 * peak_strain + 0.005 {
            return Ok(Some(Stop::Far));
        }
        Ok(None)
    }

    /// The stability check: finite state, every disk in front of every wall (a disk behind one
    /// has passed through it), no more energy held than was put in, and a time step within the
    /// stability limit of the current contacts.
    fn check(&mut self) -> Result<()> {
        match self.instability() {
            Some(what) => Err(self.unstable(what)),
            None => {
                self.st.checked_step = self.w.steps();
                Ok(())
            }
        }
    }

    /// What is wrong with the state now, if anything (see [`Test::check`]).
    fn instability(&mut self) -> Option<crate::lab::Symptom> {
        let names = ["bottom platen", "right wall", "top platen", "left wall"];
        crate::lab::instability(&mut self.w, self.dt, self.st.energy0, self.st.work, &names)
    }

    /// Marks the run unstable and builds the error: the step, what was seen, the likely cause
    /// and the fix, and where the valid outputs end.
    fn unstable(&mut self, what: crate::lab::Symptom) -> CliError {
        let step = self.w.steps();
        let phase = match self.st.phase {
            Phase::Consolidating { .. } => "consolidation",
            _ => "loading",
        };
        let ends = match self.st.curve.last() {
            Some(p) => format!(
                "The outputs keep the {} curve points up to axial strain {:.5}; the last passed check was at step {}",
                self.st.curve.len(),
                p.axial_strain,
                self.st.checked_step
            ),
            None => format!(
                "No curve point was recorded (the last passed check was at step {})",
                self.st.checked_step
            ),
        };
        let msg = crate::lab::unstable_message(
            step,
            phase,
            &what,
            self.dt,
            self.controls.dt_safety,
            "--strain-rate",
            &ends,
        );
        self.st.phase = Phase::Unstable(msg.clone());
        CliError::Unstable(msg)
    }

    /// What the test has produced so far (all of it once [`Test::done`]). Snapshots are
    /// delivered by [`Event::Snapshot`] and are not repeated here.
    pub fn result(&self) -> TriaxialResult {
        TriaxialResult {
            curve: self.st.curve.clone(),
            particles: self.particles,
            bonds: self.st.bonds,
            steps: self.w.steps(),
            dt: self.dt,
            consolidation_steps: self.st.consolidation_steps,
            snapshots: Vec::new(),
            stop_reason: match &self.st.phase {
                Phase::Done(s) => s.text(),
                Phase::Unstable(_) => "unstable",
                _ => "interrupted",
            },
        }
    }

    /// The state at the highest q recorded (outside unload-reload cycles), if any.
    pub fn peak_snapshot(&self) -> Option<&Snapshot> {
        self.st.peak_snapshot.as_ref()
    }

    /// A snapshot of the state now, at the last curve point's strain: the end of the run
    /// once [`Test::done`].
    pub fn end_snapshot(&self) -> Snapshot {
        let e = self.st.curve.last().map_or(0.0, |p| p.axial_strain);
        self.snapshot_now(e)
    }

    /// The candidate frames kept so far (each delivered by an [`Event::Snapshot`]).
    pub fn kept_frames(&self) -> &[Kept] {
        self.st.frames.kept()
    }

    /// The `--snapshots` series of the run so far, in time order (see [`Frames::choose`]):
    /// kept candidates (delivered by [`Event::Snapshot`]), the peak's and the end's.
    pub fn frames(&self) -> Vec<ChosenFrame> {
        let peak = self
            .st
            .peak_snapshot
            .as_ref()
            .map(|s| (s.axial_strain, s.time));
        let end = (
            self.st.curve.last().map_or(0.0, |p| p.axial_strain),
            self.w.time(),
        );
        self.st.frames.choose(peak, end)
    }
}

impl<R: Real, E: EffectSet<R>> crate::state::Checkpointed for Test<R, E> {
    fn world_bytes(&self) -> Result<Vec<u8>> {
        crate::state::world_bytes(&self.w)
    }
    fn driver_bytes(&self) -> Result<Vec<u8>> {
        crate::state::encode(&self.st)
    }
}

impl<R: Real, E: EffectSet<R>> crate::state::Stepper for Test<R, E> {
    type Event = Event;
    fn done(&self) -> bool {
        Test::done(self)
    }
    fn steps(&self) -> u64 {
        Test::steps(self)
    }
    fn tick(&mut self, events: &mut impl FnMut(Event)) -> Result<()> {
        Test::tick(self, events)
    }
}

/// The work a wall did on the disks over one step, J: `last` is that step's `[fx, fy, vx, vy]`
/// (`force`, what the disks did to the wall, at the step's start, and the velocity it then
/// moved at), `now` the next step's, whose force is the one at the step's end. The mean of the
/// two forces times the displacement is exact for a linear contact; the force of the start
/// alone books a phantom `k (v dt)^2 / 2` per contact per step, which the servo's fast first
/// moves of a consolidation (walls at up to a metre per second) summed to ten times the energy
/// the assembly held, so the energy check then stopped sound fast runs as blow-ups.
fn wall_work(last: [f64; 4], now: [f64; 4], dt: f64) -> f64 {
    // The disks feel the opposite of `force`.
    -0.5 * ((last[0] + now[0]) * last[2] + (last[1] + now[1]) * last[3]) * dt
}

#[cfg(test)]
mod tests {
    use super::wall_work;

    /// A wall pressed into a linear spring (stiffness k, overlap d0) moves away at speed v:
    /// the work booked step by step must equal the energy the spring gives up, 1/2 k d0^2 -
    /// 1/2 k d^2, to rounding, however coarse the steps.
    #[test]
    fn a_wall_leaving_a_linear_spring_books_the_springs_energy() {
        let (k, d0, v, dt) = (2e9, 5e-6, 1.0, 4e-7);
        let force = |x: f64| -> f64 { (k * (d0 - x)).max(0.0) };
        let (mut x, mut work, mut last) = (0.0, 0.0, [0.0; 4]);
        let mut one_ended = 0.0;
        for _ in 0..10 {
            // The spring pushes the wall along +x; the wall moves along +x.
            let now = [force(x), 0.0, v, 0.0];
            work += wall_work(last, now, dt);
            one_ended -= now[0] * now[2] * dt;
            last = now;
            x += v * dt;
        }
        work += wall_work(last, [force(x), 0.0, 0.0, 0.0], dt);
        let released = 0.5 * k * d0 * d0 - 0.5 * k * (d0 - x).max(0.0).powi(2);
        assert!(
            (work + released).abs() < 1e-12 * released,
            "{work} vs {released}"
        );
        // The force of the step's start alone overstates the release by 1/2 k (v dt)^2 a step.
        let phantom = 10.0 * 0.5 * k * (v * dt).powi(2);
        assert!(((one_ended + released) + phantom).abs() < 1e-9 * released);
    }
}
