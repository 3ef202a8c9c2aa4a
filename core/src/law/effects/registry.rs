//! The one list of effects, and what it generates: names, documentation, the `NAME=VALUE`
//! parser, [`EffectValues`], the [`Combined`] effect and the once-per-run [`dispatch`].
//!
//! Adding an effect is its module, its `pub mod` line in `effects/mod.rs`, and one line in
//! the `registry!` call at the end of this file; the command line, `dem-cli effects`,
//! `summary.json` and the model files pick it up from here.

use super::{BondCheck, ContactForce, Effect};
use crate::law::parallel_bond::Bond;
use crate::law::{BondStatus, Interaction, Kinematics, PairStiffness};
use crate::real::Real;

/// What a user needs to know of an effect's value.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EffectInfo {
    /// What the value means (one line).
    pub meaning: &'static str,
    /// Unit of the value (`-` when dimensionless).
    pub unit: &'static str,
    /// Smallest accepted value (always 0: off).
    pub min: f64,
    /// Largest accepted value.
    pub max: f64,
    /// The range where the effect is useful, in words.
    pub useful: &'static str,
    /// The upper end of the useful range, as a number: the largest value diagnose scans.
    pub useful_max: f64,
    /// What a lab curve shows when the model lacks this effect, in a geomechanics user's
    /// words (diagnose quotes it when the effect ranks first).
    pub symptom: &'static str,
}

/// An effect's registry entry: its name and [`EffectInfo`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EffectDoc {
    /// Name on the command line and in files.
    pub name: &'static str,
    /// Its value's documentation.
    pub info: EffectInfo,
}

/// What an effect module gives the registry besides its physics.
pub trait Registered<R: Real>: Effect<R> {
    /// Its documentation.
    const INFO: EffectInfo;
    /// The effect with value `v` (already checked against [`EffectInfo`]'s range).
    fn from_value(v: f64) -> Self;
}

/// An effect the registry can build from a run's [`EffectValues`]: `()`, each registered
/// effect, and [`Combined`]. Drivers are generic over it.
pub trait EffectSet<R: Real>: Effect<R> {
    /// The effect for these values.
    fn from_values(v: &EffectValues) -> Self;
}

impl<R: Real> EffectSet<R> for () {
    fn from_values(_: &EffectValues) {}
}

/// Code to run with the law's effect type, chosen once per run by [`dispatch`].
pub trait WithLaw<R: Real> {
    /// What the run gives.
    type Out;
    /// Runs with effect type `E` (build it with [`EffectSet::from_values`]).
    fn run<E: EffectSet<R>>(self) -> Self::Out;
}

/// Code to run with every registered effect's type in turn ([`for_each`]).
pub trait ForEach<R: Real> {
    /// Called with effect type `E`, registered as `name`.
    fn visit<E: EffectSet<R>>(&mut self, name: &'static str);
}

/// Why an effect setting was refused.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum EffectError<'a> {
    /// Not `NAME=VALUE`.
    Malformed(&'a str),
    /// No effect of this name.
    Unknown(&'a str),
    /// The value is not a number.
    NotANumber(&'static str, &'a str),
    /// The value is outside the effect's range.
    OutOfRange(&'static EffectDoc, f64),
}

impl core::fmt::Display for EffectError<'_> {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            EffectError::Malformed(s) => write!(
                f,
                "invalid --effect = {s}: accepted NAME=VALUE with an effect name ({})",
                Names
            ),
            EffectError::Unknown(n) => {
                write!(f, "unknown effect {n:?}: accepted are {}", Names)
            }
            EffectError::NotANumber(n, v) => {
                write!(f, "invalid effect {n} = {v}: accepted a number")
            }
            EffectError::OutOfRange(d, v) => write!(
                f,
                "invalid effect {} = {v}: accepted [{}, {}] ({}; 0 = off)",
                d.name, d.info.min, d.info.max, d.info.unit
            ),
        }
    }
}

/// The registered names, comma-separated, for messages.
pub struct Names;

impl core::fmt::Display for Names {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        for (k, d) in EFFECTS.iter().enumerate() {
            if k > 0 {
                f.write_str(", ")?;
            }
            f.write_str(d.name)?;
        }
        Ok(())
    }
}

/// The value of every registered effect for a run, in registry order (0 = off).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct EffectValues(pub [f64; N_EFFECTS]);

impl EffectValues {
    /// The registry index of effect `name`.
    pub fn index(name: &str) -> Option<usize> {
        EFFECTS.iter().position(|d| d.name == name)
    }

    /// The value of effect `name`.
    pub fn get(&self, name: &str) -> Option<f64> {
        Self::index(name).map(|i| self.0[i])
    }

    /// Sets effect `name` to `v`, checking the name and the range.
    pub fn set<'a>(&mut self, name: &'a str, v: f64) -> Result<(), EffectError<'a>> {
        let i = Self::index(name).ok_or(EffectError::Unknown(name))?;
        let d = &EFFECTS[i];
        if !(v.is_finite() && v >= d.info.min && v <= d.info.max) {
            return Err(EffectError::OutOfRange(d, v));
        }
        self.0[i] = v;
        Ok(())
    }

    /// Applies one `NAME=VALUE` setting.
    pub fn parse<'a>(&mut self, kv: &'a str) -> Result<(), EffectError<'a>> {
        let (k, v) = kv
            .split_once('=')
            .filter(|(k, _)| !k.trim().is_empty())
            .ok_or(EffectError::Malformed(kv))?;
        let (k, v) = (k.trim(), v.trim());
        let i = Self::index(k).ok_or(EffectError::Unknown(k))?;
        let x: f64 = v
            .parse()
            .map_err(|_| EffectError::NotANumber(EFFECTS[i].name, v))?;
        self.set(k, x)
    }

    /// The effects that are on, as `(name, value)` in registry order.
    pub fn active(&self) -> impl Iterator<Item = (&'static str, f64)> + '_ {
        EFFECTS
            .iter()
            .zip(self.0.iter())
            .filter(|(_, &v)| v != 0.0)
            .map(|(d, &v)| (d.name, v))
    }
}

/// Serialised as a map of the effects that are on, `name -> value` (`{}` for the baseline),
/// in JSON, TOML and the checkpoints alike; reading checks names and ranges.
#[cfg(feature = "serde")]
impl serde::Serialize for EffectValues {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        use serde::ser::SerializeMap;
        let mut m = s.serialize_map(Some(self.active().count()))?;
        for (name, v) in self.active() {
            m.serialize_entry(name, &v)?;
        }
        m.end()
    }
}

#[cfg(feature = "serde")]
impl<'de> serde::Deserialize<'de> for EffectValues {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct Key(usize);
        impl<'de> serde::Deserialize<'de> for Key {
            fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
                struct V;
                impl serde::de::Visitor<'_> for V {
                    type Value = Key;
                    fn expecting(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
                        write!(f, "an effect name ({})", Names)
                    }
                    fn visit_str<E: serde::de::Error>(self, s: &str) -> Result<Key, E> {
                        EffectValues::index(s)
                            .map(Key)
                            .ok_or_else(|| E::custom(EffectError::Unknown(s)))
                    }
                }
                d.deserialize_str(V)
            }
        }
        struct V;
        impl<'de> serde::de::Visitor<'de> for V {
            type Value = EffectValues;
            fn expecting(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
                f.write_str("a map of effect names to values")
            }
            fn visit_map<A: serde::de::MapAccess<'de>>(
                self,
                mut a: A,
            ) -> Result<EffectValues, A::Error> {
                let mut out = EffectValues::default();
                while let Some((Key(i), v)) = a.next_entry::<Key, f64>()? {
                    out.set(EFFECTS[i].name, v)
                        .map_err(<A::Error as serde::de::Error>::custom)?;
                }
                Ok(out)
            }
        }
        d.deserialize_map(V)
    }
}

/// Runs `v` with the effect type for `values`: `()` when none is on, the effect's own type
/// when exactly one is, [`Combined`] when several are. Called once per run, outside the
/// time loop.
pub fn dispatch<R: Real, V: WithLaw<R>>(values: &EffectValues, v: V) -> V::Out {
    let mut on = values.0.iter().enumerate().filter(|(_, &x)| x != 0.0);
    match (on.next(), on.next()) {
        (None, _) => v.run::<()>(),
        (Some((i, _)), None) => dispatch_one(i, v),
        _ => v.run::<Combined<R>>(),
    }
}

macro_rules! registry {
    ($($name:ident: $m:ident::$ty:ident),+ $(,)?) => {
        $(use super::$m::$ty;)+

        #[allow(non_camel_case_types)]
        #[derive(Clone, Copy)]
        enum Slot {
            $($name),+
        }

        /// Number of registered effects.
        pub const N_EFFECTS: usize = [$(Slot::$name),+].len();

        /// Every registered effect, in registry order.
        pub const EFFECTS: [EffectDoc; N_EFFECTS] = [$(EffectDoc {
            name: stringify!($name),
            info: <$ty<f64> as Registered<f64>>::INFO,
        }),+];

        $(impl<R: Real> EffectSet<R> for $ty<R> {
            fn from_values(v: &EffectValues) -> Self {
                <$ty<R> as Registered<R>>::from_value(v.0[Slot::$name as usize])
            }
        })+

        /// Calls `v` once with each registered effect's type, in registry order (for code that
        /// must cover every effect, such as tests, without listing them).
        pub fn for_each<R: Real, V: ForEach<R>>(v: &mut V) {
            $(v.visit::<$ty<R>>(stringify!($name));)+
        }

        fn dispatch_one<R: Real, V: WithLaw<R>>(i: usize, v: V) -> V::Out {
            $(if i == Slot::$name as usize {
                return v.run::<$ty<R>>();
            })+
            v.run::<Combined<R>>()
        }

        /// Every registered effect at once, each with its own value (0 = that one off).
        #[derive(Debug, Clone, Copy, PartialEq)]
        pub struct Combined<R: Real> {
            $(#[doc = concat!("The `", stringify!($name), "` effect.")]
            pub $name: $ty<R>,)+
        }

        /// The states of [`Combined`]'s effects.
        #[derive(Debug, Clone, Copy, Default, PartialEq)]
        #[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
        #[cfg_attr(feature = "serde", serde(bound = ""))]
        pub struct CombinedState<R: Real> {
            $(#[doc = concat!("State of `", stringify!($name), "`.")]
            pub $name: <$ty<R> as Effect<R>>::State,)+
        }

        impl<R: Real> EffectSet<R> for Combined<R> {
            fn from_values(v: &EffectValues) -> Self {
                Combined {
                    $($name: <$ty<R> as EffectSet<R>>::from_values(v),)+
                }
            }
        }

        impl<R: Real> Effect<R> for Combined<R> {
            type State = CombinedState<R>;

            #[inline(always)]
            fn install(&self, bond: &mut Bond<R>, u: R) -> bool {
                let mut made = true;
                $(made &= self.$name.install(bond, u);)+
                made
            }

            #[inline(always)]
            fn normal(
                &self,
                k: &Kinematics<R>,
                kn: R,
                normal: R,
                cemented: bool,
                state: &mut Self::State,
                dt: R,
            ) -> R {
                let mut f = normal;
                $(f = self.$name.normal(k, kn, f, cemented, &mut state.$name, dt);)+
                f
            }

            #[inline(always)]
            fn strength(&self, k: &Kinematics<R>, ten: R, coh: R) -> (R, R) {
                let s = (ten, coh);
                $(let s = self.$name.strength(k, s.0, s.1);)+
                s
            }

            #[inline(always)]
            fn failure(
                &self,
                c: &BondCheck<'_, R>,
                b: &mut Bond<R>,
                state: &mut Self::State,
            ) -> Option<BondStatus> {
                // The first effect that decides, decides (only one yields: softening).
                $(if let Some(s) = self.$name.failure(c, b, &mut state.$name) {
                    return Some(s);
                })+
                None
            }

            #[inline(always)]
            fn extras(
                &self,
                k: &Kinematics<R>,
                c: &ContactForce<R>,
                out: &mut Interaction<R>,
                state: &mut Self::State,
                dt: R,
            ) {
                $(self.$name.extras(k, c, out, &mut state.$name, dt);)+
            }

            #[inline(always)]
            fn holds(state: &Self::State) -> bool {
                false $(|| <$ty<R> as Effect<R>>::holds(&state.$name))+
            }

            #[inline(always)]
            fn separated(state: &mut Self::State) {
                $(<$ty<R> as Effect<R>>::separated(&mut state.$name);)+
            }

            #[inline(always)]
            fn stiffness(&self, k: &Kinematics<R>, ks: R, p: &mut PairStiffness<R>) {
                $(self.$name.stiffness(k, ks, p);)+
            }

            #[inline(always)]
            fn energy(&self, k: &Kinematics<R>, ks: R, state: &Self::State) -> R {
                R::ZERO $(+ self.$name.energy(k, ks, &state.$name))+
            }
        }
    };
}

// The registry: one line per effect, `name: module::Type`. The name is the one users type.
registry! {
    softening: softening::BondSoftening,
    rolling: rolling::RollingResistance,
    dilation: dilation::ShearDilation,
    partial_bonding: partial_bonding::PartialBonding,
    strength_scatter: strength_scatter::StrengthScatter,
    rate_strength: rate_strength::RateStrength,
}
