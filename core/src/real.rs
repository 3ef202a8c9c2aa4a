//! The precision trait: one `Real` for `f32` and `f64`, each with its glam vector type.
//!
//! Every piece of physics in the kernel is written once against [`Real`]; the precision is a
//! type parameter chosen by the caller. Math goes through `libm` so the kernel behaves the same
//! with and without `std` (and on targets that have no float library at all); the square root
//! alone is the compiler's own under `std`, which IEEE 754 makes bit-identical to libm's.

use core::fmt::Debug;
use core::ops::{Add, AddAssign, Div, DivAssign, Mul, MulAssign, Neg, Sub, SubAssign};

/// `serde::Serialize + DeserializeOwned` when the `serde` feature is on, nothing otherwise,
/// so that parameter and state types can derive serde generically over the precision.
#[cfg(feature = "serde")]
pub trait MaybeSerde: serde::Serialize + serde::de::DeserializeOwned {}
#[cfg(feature = "serde")]
impl<T: serde::Serialize + serde::de::DeserializeOwned> MaybeSerde for T {}
/// `serde::Serialize + DeserializeOwned` when the `serde` feature is on, nothing otherwise.
#[cfg(not(feature = "serde"))]
pub trait MaybeSerde {}
#[cfg(not(feature = "serde"))]
impl<T> MaybeSerde for T {}

/// A 2D vector over a [`Real`]; implemented by `glam::Vec2` and `glam::DVec2`.
pub trait Vector<R>:
    Copy
    + MaybeSerde
    + Default
    + Debug
    + PartialEq
    + Send
    + Sync
    + Add<Output = Self>
    + Sub<Output = Self>
    + Neg<Output = Self>
    + Mul<R, Output = Self>
    + Div<R, Output = Self>
    + AddAssign
    + SubAssign
    + 'static
{
    /// The zero vector.
    const ZERO: Self;
    /// Builds a vector from its components.
    fn new(x: R, y: R) -> Self;
    /// The x component.
    fn x(self) -> R;
    /// The y component.
    fn y(self) -> R;
    /// Dot product.
    fn dot(self, o: Self) -> R;
    /// 2D cross product `self.x * o.y - self.y * o.x` (the z of the 3D cross product).
    fn perp_dot(self, o: Self) -> R;
    /// The vector turned by +90 degrees: `(-y, x)`.
    fn perp(self) -> Self;
    /// Squared length.
    fn length_squared(self) -> R;
}

/// A floating-point precision the kernel can run in.
pub trait Real:
    Copy
    + MaybeSerde
    + Default
    + Debug
    + PartialEq
    + PartialOrd
    + Send
    + Sync
    + Add<Output = Self>
    + Sub<Output = Self>
    + Mul<Output = Self>
    + Div<Output = Self>
    + Neg<Output = Self>
    + AddAssign
    + SubAssign
    + MulAssign
    + DivAssign
    + 'static
{
    /// The glam vector type of this precision.
    type V2: Vector<Self>;
    /// 0
    const ZERO: Self;
    /// 1
    const ONE: Self;
    /// 2
    const TWO: Self;
    /// 1/2
    const HALF: Self;
    /// pi
    const PI: Self;
    /// Largest finite value.
    const MAX: Self;
    /// Machine epsilon.
    const EPSILON: Self;
    /// Name used in outputs (`"f32"` or `"f64"`).
    const NAME: &'static str;
    /// Converts from f64 (rounding for f32).
    fn of(v: f64) -> Self;
    /// Converts to f64 (exact).
    fn f64(self) -> f64;
    /// Square root.
    fn sqrt(self) -> Self;
    /// Absolute value.
    fn abs(self) -> Self;
    /// Tangent.
    fn tan(self) -> Self;
    /// Sine.
    fn sin(self) -> Self;
    /// Cosine.
    fn cos(self) -> Self;
    /// Four-quadrant arc tangent of `self / x`.
    fn atan2(self, x: Self) -> Self;
    /// Minimum (no NaN handling needed: kernel values are finite or caught by the caller).
    #[inline(always)]
    fn min(self, o: Self) -> Self {
        if self < o {
            self
        } else {
            o
        }
    }
    /// Maximum.
    #[inline(always)]
    fn max(self, o: Self) -> Self {
        if self > o {
            self
        } else {
            o
        }
    }
    /// `self` with the sign of `s` (0 keeps +).
    fn copysign(self, s: Self) -> Self;
    /// True when neither NaN nor infinite.
    fn is_finite(self) -> bool;
    /// Converts an index or count.
    #[inline(always)]
    fn of_usize(n: usize) -> Self {
        Self::of(n as f64)
    }
}

macro_rules! impl_real {
    ($t:ty, $v:ty, $name:literal, $sqrt:path, $tan:path, $sin:path, $cos:path, $atan2:path, $copysign:path) => {
        impl Vector<$t> for $v {
            const ZERO: Self = <$v>::ZERO;
            #[inline(always)]
            fn new(x: $t, y: $t) -> Self {
                <$v>::new(x, y)
            }
            #[inline(always)]
            fn x(self) -> $t {
                self.x
            }
            #[inline(always)]
            fn y(self) -> $t {
                self.y
            }
            #[inline(always)]
            fn dot(self, o: Self) -> $t {
                self.x * o.x + self.y * o.y
            }
            #[inline(always)]
            fn perp_dot(self, o: Self) -> $t {
                self.x * o.y - self.y * o.x
            }
            #[inline(always)]
            fn perp(self) -> Self {
                <$v>::new(-self.y, self.x)
            }
            #[inline(always)]
            fn length_squared(self) -> $t {
                self.x * self.x + self.y * self.y
            }
        }

        impl Real for $t {
            type V2 = $v;
            const ZERO: Self = 0.0;
            const ONE: Self = 1.0;
            const TWO: Self = 2.0;
            const HALF: Self = 0.5;
            const PI: Self = core::f64::consts::PI as $t;
            const MAX: Self = <$t>::MAX;
            const EPSILON: Self = <$t>::EPSILON;
            const NAME: &'static str = $name;
            #[inline(always)]
            fn of(v: f64) -> Self {
                v as $t
            }
            #[inline(always)]
            fn f64(self) -> f64 {
                self as f64
            }
            #[inline(always)]
            fn sqrt(self) -> Self {
                // libm's x86 square root is an inline `sqrtsd` in the legacy SSE encoding: in a
                // build with AVX enabled (`-C target-cpu=native`) every call pays an SSE/AVX
                // transition, and the peer benchmark ran 7x slower in f64 (benches/README.md).
                // The compiler's own square root has neither problem, and is also correctly
                // rounded, so the bits do not change.
                #[cfg(feature = "std")]
                return <$t>::sqrt(self);
                #[cfg(not(feature = "std"))]
                return $sqrt(self);
            }
            #[inline(always)]
            fn abs(self) -> Self {
                if self < 0.0 {
                    -self
                } else {
                    self
                }
            }
            #[inline(always)]
            fn tan(self) -> Self {
                $tan(self)
            }
            #[inline(always)]
            fn sin(self) -> Self {
                $sin(self)
            }
            #[inline(always)]
            fn cos(self) -> Self {
                $cos(self)
            }
            #[inline(always)]
            fn atan2(self, x: Self) -> Self {
                $atan2(self, x)
            }
            #[inline(always)]
            fn copysign(self, s: Self) -> Self {
                $copysign(self, s)
            }
            #[inline(always)]
            fn is_finite(self) -> bool {
                <$t>::is_finite(self)
            }
        }
    };
}

impl_real!(
    f32,
    glam::Vec2,
    "f32",
    libm::sqrtf,
    libm::tanf,
    libm::sinf,
    libm::cosf,
    libm::atan2f,
    libm::copysignf
);
impl_real!(
    f64,
    glam::DVec2,
    "f64",
    libm::sqrt,
    libm::tan,
    libm::sin,
    libm::cos,
    libm::atan2,
    libm::copysign
);

/// Shorthand for the vector type of a precision.
pub type V2<R> = <R as Real>::V2;

/// Builds a vector of precision `R`.
#[inline(always)]
pub fn v2<R: Real>(x: R, y: R) -> V2<R> {
    <V2<R> as Vector<R>>::new(x, y)
}
