//! Which particle snapshots (`--snapshots N`) a compression test keeps: N frames spread over
//! the run actually made, one of them at the peak and one at the end.
//!
//! The end of a run is not known in advance (a stop rule ends it past the peak), so frames
//! cannot be placed at fixed strains. Instead the driver keeps candidate frames at curve
//! points, at most 2N of them: one every `every` of axial strain, and whenever there are more
//! than 2N, every other one is dropped and `every` doubles, so the candidates stay evenly
//! spread over the loading so far. The state at the highest q is held apart (the peak frame).
//! At the end, the frames are the peak, the end, and the N - 2 candidates nearest to evenly
//! spaced strains from the first candidate to the end.

use serde::{Deserialize, Serialize};

/// A candidate frame kept so far (its snapshot is with the caller, under `id`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Kept {
    /// The candidate's number, unique within the run.
    pub id: u32,
    /// Axial strain.
    pub strain: f64,
    /// Simulated time, s.
    pub time: f64,
}

/// Where a chosen frame's snapshot comes from.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FrameSource {
    /// A kept candidate, by id.
    Kept(u32),
    /// The state at the peak.
    Peak,
    /// The state at the end of the run.
    End,
}

/// One frame of the final series.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ChosenFrame {
    /// Where its snapshot comes from.
    pub source: FrameSource,
    /// Axial strain.
    pub strain: f64,
    /// Simulated time, s.
    pub time: f64,
}

/// The candidate frames of a run in progress (part of the driver's state).
#[derive(Debug, Clone, Default, Serialize, Deserialize)]
pub struct Frames {
    wanted: usize,
    kept: Vec<Kept>,
    every: f64,
    next: f64,
    ids: u32,
}

impl Frames {
    /// A schedule for `wanted` frames (0 for none), candidates at first `every` apart.
    pub fn new(wanted: usize, every: f64) -> Self {
        Frames {
            wanted,
            kept: Vec::new(),
            every,
            next: f64::MIN,
            ids: 0,
        }
    }

    /// The candidates kept so far.
    pub fn kept(&self) -> &[Kept] {
        &self.kept
    }

    /// A curve point at axial strain `strain`, time `time`: the id of a new candidate to take
    /// there, if one is due, and the ids of the candidates the thinning drops.
    pub fn offer(&mut self, strain: f64, time: f64) -> Option<(u32, Vec<u32>)> {
        if self.wanted == 0 || strain < self.next {
            return None;
        }
        let id = self.ids;
        self.ids += 1;
        self.kept.push(Kept { id, strain, time });
        self.next = strain + self.every;
        let mut dropped = Vec::new();
        if self.kept.len() > 2 * self.wanted {
            let mut k = 0;
            self.kept.retain(|c| {
                k += 1;
                let keep = k % 2 == 1;
                if !keep {
                    dropped.push(c.id);
                }
                keep
            });
            self.every *= 2.0;
            let last = self.kept.last().map_or(strain, |c| c.strain);
            self.next = last + self.every;
        }
        Some((id, dropped))
    }

    /// The final series, in time order: at most `wanted` frames, the peak's (`peak`: strain
    /// and time, if a peak was recorded) and the end's among them.
    pub fn choose(&self, peak: Option<(f64, f64)>, end: (f64, f64)) -> Vec<ChosenFrame> {
        if self.wanted == 0 {
            return Vec::new();
        }
        let mut out = Vec::new();
        if let Some((strain, time)) = peak {
            out.push(ChosenFrame {
                source: FrameSource::Peak,
                strain,
                time,
            });
        }
        if peak.is_none_or(|p| p.1 != end.1) {
            out.push(ChosenFrame {
                source: FrameSource::End,
                strain: end.0,
                time: end.1,
            });
        }
        let others = self.wanted.saturating_sub(out.len());
        let start = self.kept.first().map_or(0.0, |c| c.strain);
        let mut used = vec![false; self.kept.len()];
        let taken: Vec<f64> = out.iter().map(|f| f.time).collect();
        for k in 0..others {
            let target = start + (end.0 - start) * k as f64 / others as f64;
            let best = self
                .kept
                .iter()
                .enumerate()
                .filter(|(n, c)| !used[*n] && !taken.contains(&c.time))
                .min_by(|a, b| {
                    (a.1.strain - target)
                        .abs()
                        .total_cmp(&(b.1.strain - target).abs())
                });
            if let Some((n, c)) = best {
                used[n] = true;
                out.push(ChosenFrame {
                    source: FrameSource::Kept(c.id),
                    strain: c.strain,
                    time: c.time,
                });
            }
        }
        out.truncate(self.wanted);
        out.sort_by(|a, b| a.time.total_cmp(&b.time));
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn candidates_stay_between_n_and_2n_and_evenly_spread() {
        let mut f = Frames::new(5, 1e-4);
        let mut live = std::collections::BTreeSet::new();
        for k in 0..1000 {
            let e = k as f64 * 1e-4;
            if let Some((id, dropped)) = f.offer(e, e) {
                live.insert(id);
                for d in dropped {
                    assert!(live.remove(&d), "dropped {d} twice or never kept");
                }
            }
            if k >= 10 {
                assert!((5..=10).contains(&f.kept().len()), "{}", f.kept().len());
            }
        }
        let ids: Vec<u32> = f.kept().iter().map(|c| c.id).collect();
        assert_eq!(live.into_iter().collect::<Vec<_>>(), ids);
        let gaps: Vec<f64> = f
            .kept()
            .windows(2)
            .map(|w| w[1].strain - w[0].strain)
            .collect();
        let (lo, hi) = gaps
            .iter()
            .fold((f64::MAX, 0.0f64), |(a, b), &g| (a.min(g), b.max(g)));
        // Even to within the curve points' spacing that each gap may overshoot by (10 %).
        assert!(hi <= 1.1 * lo, "uneven gaps {gaps:?}");
    }

    #[test]
    fn the_series_has_n_frames_with_the_peak_and_the_end() {
        let mut f = Frames::new(5, 1e-4);
        for k in 0..80 {
            let e = k as f64 * 1e-4;
            f.offer(e, e);
        }
        let peak = (0.0031, 0.0031);
        let end = (0.0079, 0.0079);
        let s = f.choose(Some(peak), end);
        assert_eq!(s.len(), 5, "{s:?}");
        assert!(s
            .iter()
            .any(|x| x.source == FrameSource::Peak && x.strain == peak.0));
        assert_eq!(s.last().unwrap().source, FrameSource::End);
        assert!(s.windows(2).all(|w| w[0].time < w[1].time), "{s:?}");
        // Spread over the run: the first frame near its start.
        assert!(s[0].strain < 0.001, "{s:?}");
        // None asked, none given; a run ending at its peak gives the peak once.
        assert!(Frames::new(0, 1e-4).choose(Some(peak), end).is_empty());
        let at_end = f.choose(Some(end), end);
        assert_eq!(at_end.len(), 5);
        assert_eq!(at_end.iter().filter(|x| x.time == end.1).count(), 1);
    }
}
