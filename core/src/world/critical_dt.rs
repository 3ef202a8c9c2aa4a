//! The critical time step of the current contacts, from the stiffness the law reports.

use super::kinematics::{kinematics, wall_kinematics};
use super::{Load, World};
use crate::body::branch;
use crate::integrate::body_critical_dt;
use crate::law::ContactLaw;
use crate::real::{Real, Vector, V2};
use crate::storage::{CapacityError, Storage};

impl<R: Real, L: ContactLaw<R>, S: Storage> World<R, L, S> {
    /// The critical time step `min over disks of min(sqrt(m/k_tran), sqrt(I/k_rot))` from the
    /// current contacts (touching pairs, intact bonds and walls), before any safety factor.
    /// `None` when no disk has a stiffness yet.
    pub fn critical_dt(&mut self) -> Result<Option<R>, CapacityError> {
        if self.needs_rebuild {
            self.rebuild()?;
        }
        for l in self.loads.iter_mut() {
            *l = Load::default();
        }
        for c in self.contacts.iter() {
            let (a, b) = (&self.disks[c.i as usize], &self.disks[c.j as usize]);
            let l = branch(a, b);
            let d = l.length_squared().sqrt();
            if d <= R::ZERO {
                continue;
            }
            let k = kinematics(a, b, l, d, true);
            if k.gap >= R::ZERO && !L::cohesive(&c.hist) {
                continue;
            }
            let s = self.law.stiffness(&k, &c.hist);
            let li = &mut self.loads[c.i as usize];
            li.force += V2::<R>::new(s.translational, R::ZERO);
            li.torque += s.rotational_i;
            let lj = &mut self.loads[c.j as usize];
            lj.force += V2::<R>::new(s.translational, R::ZERO);
            lj.torque += s.rotational_j;
        }
        for wc in self.wall_contacts.iter() {
            let (d, w) = (&self.disks[wc.i as usize], &self.walls[wc.wall as usize]);
            if let Some(k) = wall_kinematics(d, w) {
                if k.gap < R::ZERO {
                    let s = self.law.wall_stiffness(&w.params, &k);
                    let l = &mut self.loads[wc.i as usize];
                    l.force += V2::<R>::new(s.translational, R::ZERO);
                    l.torque += s.rotational_i;
                }
            }
        }
        let mut dt: Option<R> = None;
        for (d, l) in self.disks.iter().zip(self.loads.iter_mut()) {
            let b = body_critical_dt(d, l.force.x(), l.torque);
            if b < R::MAX {
                dt = Some(dt.map_or(b, |x: R| x.min(b)));
            }
            *l = Load::default();
        }
        Ok(dt)
    }
}
