//! Custom burn operations for the hot spots of the networks, with hand-written kernels and
//! backward passes, registered through burn's backend-extension API (training still runs on
//! burn's autodiff: these are ordinary nodes of its graph).
//!
//! * [`tanh`]: burn-flex evaluates `tanh` with libm's scalar `tanhf` (and `sigmoid` with scalar
//!   `expf`), and its autodiff recomputes the function in the backward pass; profiling showed
//!   this to be about a third of all PPO update time. Here the forward pass is one vectorisable
//!   loop ([`tanh_f32`]) and the backward pass one loop `g·(1 − y²)` over the saved output.
//!
//! Why hand-written: no burn backend op computes a vectorised tanh on the CPU, and the
//! extension API is burn's documented way to add one.

use burn::backend::autodiff::checkpoint::base::Checkpointer;
use burn::backend::autodiff::checkpoint::strategy::CheckpointStrategy;
use burn::backend::autodiff::grads::Gradients;
use burn::backend::autodiff::ops::{Backward, Ops, OpsKind};
use burn::backend::flex::FlexTensor;
use burn::backend::ops::FloatTensorOps;
use burn::backend::tensor::FloatTensor;
use burn::backend::{Autodiff, Backend, Dispatch, Flex, backend_extension};
use burn::tensor::{DType, Tensor, TensorData};

/// Clamp of the tanh argument: `tanh(9) = 1 − 3·10⁻⁸`, which is 1 in f32.
const TANH_CLAMP: f32 = 9.0;
/// ln 2 split in a high part exact in f32 and the remainder (Cody–Waite reduction).
const LN2_HI: f32 = 0.693_145_75;
const LN2_LO: f32 = 1.428_606_8e-6;
/// 1.5·2²³: adding and subtracting it rounds an f32 of magnitude < 2²² to an integer.
const ROUND_MAGIC: f32 = 12_582_912.0;

/// `tanh(x)` in f32 with an absolute error below 2·10⁻⁷, branch-free so that loops over it
/// vectorise: `tanh|x| = (1 − e)/(1 + e)` with `e = exp(−2|x|)`, the exponential by range
/// reduction to `r ∈ [−ln2/2, ln2/2]` and a degree-6 Taylor polynomial (relative error
/// ≈ 1.2·10⁻⁷), then the sign of `x`. NaN stays NaN.
#[inline(always)]
pub fn tanh_f32(x: f32) -> f32 {
    let a = x.abs().min(TANH_CLAMP);
    let y = -2.0 * a;
    // Rounded k = round(y·log2 e): in `shifted` (magnitude ≈ 1.5·2²³, ulp 1) the low mantissa
    // bits hold k, so 2^k is built with integer ops only (no float→int conversion, which
    // would not vectorise).
    let shifted = y * std::f32::consts::LOG2_E + ROUND_MAGIC;
    let k = shifted - ROUND_MAGIC;
    let r = (y - k * LN2_HI) - k * LN2_LO;
    let p = 1.0
        + r * (1.0
            + r * (0.5
                + r * (1.0 / 6.0 + r * (1.0 / 24.0 + r * (1.0 / 120.0 + r * (1.0 / 720.0))))));
    // k ∈ [−26, 0], so 2^k is a normal f32: exponent field k + 127.
    let k_bits = shifted.to_bits().wrapping_sub(ROUND_MAGIC.to_bits());
    let scale = f32::from_bits(k_bits.wrapping_add(127) << 23);
    let e = p * scale;
    let t = ((1.0 - e) / (1.0 + e)).copysign(x);
    if x.is_nan() { x } else { t }
}

/// Defines `fn $name(args)` that runs `$body` compiled for AVX2 + FMA when the CPU has them
/// (the build targets baseline x86-64, whose SSE2 loops are half as wide), else as compiled.
macro_rules! multiversion {
    ($vis:vis fn $name:ident ( $($arg:ident : $ty:ty),* ) $body:block) => {
        $vis fn $name($($arg: $ty),*) {
            #[cfg(target_arch = "x86_64")]
            {
                #[target_feature(enable = "avx2,fma")]
                fn wide($($arg: $ty),*) $body
                if std::arch::is_x86_feature_detected!("avx2")
                    && std::arch::is_x86_feature_detected!("fma")
                {
                    // SAFETY: the CPU supports the features `wide` was compiled for.
                    return unsafe { wide($($arg),*) };
                }
            }
            $body
        }
    };
}
pub(crate) use multiversion;

multiversion!(
    pub(crate) fn tanh_slice(x: &mut [f32]) {
        for v in x.iter_mut() {
            *v = tanh_f32(*v);
        }
    }
);

multiversion!(
    fn tanh_grad_slice(g: &mut [f32], y: &[f32]) {
        for (g, &y) in g.iter_mut().zip(y) {
            *g *= 1.0 - y * y;
        }
    }
);

/// A contiguous f32 copy (or the tensor itself when it is already unique and contiguous).
fn owned_f32(t: FlexTensor) -> (Vec<f32>, burn::tensor::Shape) {
    let shape = t.layout().shape().clone();
    let data = t.into_data();
    let v = data
        .try_into_vec::<f32>()
        .unwrap_or_else(|e| panic!("fused ops take f32 tensors: {e:?}"));
    (v, shape)
}

fn from_vec(v: Vec<f32>, shape: burn::tensor::Shape) -> FlexTensor {
    FlexTensor::from_data(TensorData::new(v, shape))
}

/// The flex forward of [`tanh`].
fn flex_tanh(x: FlexTensor) -> FlexTensor {
    if x.dtype() != DType::F32 {
        return Flex::float_tanh(x);
    }
    let (mut v, shape) = owned_f32(x);
    tanh_slice(&mut v);
    from_vec(v, shape)
}

/// Operations with hand-written kernels (flex) and backward passes (autodiff over flex).
#[backend_extension(Flex, Autodiff)]
pub trait FusedOps: Backend {
    /// Elementwise `tanh`.
    fn fused_tanh(x: FloatTensor<Self>) -> FloatTensor<Self>;
}

impl FusedOps for Flex {
    fn fused_tanh(x: FloatTensor<Self>) -> FloatTensor<Self> {
        flex_tanh(x)
    }
}

/// Backward of tanh: `g·(1 − y²)` with the saved output `y`.
#[derive(Debug)]
struct TanhBackward;

impl Backward<Flex, 1> for TanhBackward {
    type State = FlexTensor;

    fn backward(
        self,
        ops: Ops<Self::State, 1>,
        grads: &mut Gradients,
        _checkpointer: &mut Checkpointer,
    ) {
        let [parent] = ops.parents;
        let grad = grads.consume::<Flex>(&ops.node);
        let Some(parent) = parent else {
            return;
        };
        let y = ops.state;
        let out = if y.dtype() == DType::F32 && grad.dtype() == DType::F32 {
            let (mut g, shape) = owned_f32(grad);
            let (yv, _) = owned_f32(y);
            tanh_grad_slice(&mut g, &yv);
            from_vec(g, shape)
        } else {
            let one_minus =
                Flex::float_add_scalar(Flex::float_neg(Flex::float_mul(y.clone(), y)), 1f32.into());
            Flex::float_mul(grad, one_minus)
        };
        grads.register::<Flex>(parent.id, out);
    }
}

impl<C: CheckpointStrategy> FusedOps for Autodiff<Flex, C> {
    fn fused_tanh(x: FloatTensor<Self>) -> FloatTensor<Self> {
        match TanhBackward
            .prepare::<C>([x.node()])
            .compute_bound()
            .stateful()
        {
            OpsKind::Tracked(prep) => {
                let y = flex_tanh(x.into_primitive());
                prep.finish(y.clone(), y)
            }
            OpsKind::UnTracked(prep) => prep.finish(flex_tanh(x.into_primitive())),
        }
    }
}

/// Elementwise `tanh` of a tensor on a flex device (with or without autodiff).
pub fn tanh<const D: usize>(x: Tensor<D>) -> Tensor<D> {
    Tensor::from_dispatch(<Dispatch as FusedOps>::fused_tanh(x.into_dispatch()))
}

#[cfg(test)]
mod tests {
    use super::*;
    use burn::tensor::Device;

    #[test]
    fn tanh_matches_libm() {
        let mut worst = 0.0f64;
        let mut x = -12.0f32;
        while x < 12.0 {
            let err = (tanh_f32(x) as f64 - (x as f64).tanh()).abs();
            worst = worst.max(err);
            x += 0.000_37;
        }
        assert!(worst < 2e-7, "max abs error {worst}");
        assert_eq!(tanh_f32(0.0), 0.0);
        assert!(tanh_f32(-0.0).is_sign_negative());
        assert_eq!(tanh_f32(f32::INFINITY), 1.0);
        assert_eq!(tanh_f32(f32::NEG_INFINITY), -1.0);
        assert!(tanh_f32(f32::NAN).is_nan());
        // Odd, and within a few ulp near 0 (relative), so small activations are not flushed.
        assert!((tanh_f32(1e-4) - 1e-4).abs() < 1e-10 + 2e-7);
    }

    #[test]
    fn forward_and_gradient_match_burns_tanh() {
        let dev = Device::flex().autodiff();
        let data: Vec<f32> = (0..48).map(|i| (i as f32 - 24.0) * 0.17).collect();
        let x1 = Tensor::<2>::from_data(TensorData::new(data.clone(), [6, 8]), &dev).require_grad();
        let x2 = Tensor::<2>::from_data(TensorData::new(data, [6, 8]), &dev).require_grad();
        let w = Tensor::<2>::from_data(
            TensorData::new(
                (0..48).map(|i| (i % 7) as f32 - 3.0).collect::<Vec<_>>(),
                [6, 8],
            ),
            &dev,
        );
        let y1 = tanh(x1.clone());
        let y2 = x2.clone().tanh();
        let l1 = (y1.clone() * w.clone()).sum();
        let l2 = (y2.clone() * w).sum();
        let g1 = x1.grad(&l1.backward()).expect("grad");
        let g2 = x2.grad(&l2.backward()).expect("grad");
        let v = |t: Tensor<2>| t.into_data().try_into_vec::<f32>().expect("f32");
        for (a, b) in v(y1).iter().zip(v(y2)) {
            assert!((a - b).abs() < 3e-7, "{a} vs {b}");
        }
        for (a, b) in v(g1).iter().zip(v(g2)) {
            assert!((a - b).abs() < 2e-6, "{a} vs {b}");
        }
    }

    #[test]
    fn works_without_autodiff() {
        let dev = Device::flex();
        let x = Tensor::<1>::from_data(TensorData::new(vec![-1.0f32, 0.5, 3.0], [3]), &dev);
        let y = tanh(x).into_data().try_into_vec::<f32>().expect("f32");
        for (a, b) in y.iter().zip([-1.0f32, 0.5, 3.0]) {
            assert!((a - b.tanh()).abs() < 2e-7);
        }
    }
}
