//! `forage export`: a policy in formats other tools load (issue #21): an ONNX
//! graph and the weights as safetensors (layout: docs/POLICY.md).
use std::path::PathBuf;

use clap::Args;

use crate::driver::load_policy_or_shipped;
use crate::policy::{ONNX_INPUT, ONNX_IR_VERSION, ONNX_OPSET, ONNX_OUTPUT};

/// Arguments of `forage export`.
#[derive(Args, Debug)]
pub struct ExportArgs {
    /// Policy file (JSON) [default: policies/paper.json, or, where the current
    /// folder has no such file, the copy built into forage].
    #[arg(long)]
    pub policy: Option<PathBuf>,
    /// Write the network as an ONNX model (opset 17, float32; input `obs`
    /// [batch, 6], output `action` [batch, 3], the raw action before the clip to [−1, 1]).
    #[arg(long, value_name = "FILE", required_unless_present = "safetensors")]
    pub onnx: Option<PathBuf>,
    /// Write the weights (float64, exactly the policy file's) and the
    /// architecture as a safetensors file.
    #[arg(long, value_name = "FILE")]
    pub safetensors: Option<PathBuf>,
}

/// Run `forage export`.
pub fn run(a: ExportArgs) -> anyhow::Result<()> {
    let (policy, name) = load_policy_or_shipped(a.policy.as_deref())?;
    let sizes = &policy.arch.sizes;
    println!(
        "policy       {name}: {sizes:?} {:?}{}",
        policy.arch.activations,
        if policy.obs_norm.is_some() {
            ", observation normalisation"
        } else {
            ""
        }
    );
    if let Some(p) = &a.onnx {
        // The policy's write errors name the file already.
        policy.save_onnx(p)?;
        println!(
            "wrote        {} (ONNX IR {ONNX_IR_VERSION}, opset {ONNX_OPSET}, float32: {ONNX_INPUT} [batch, {}] -> {ONNX_OUTPUT} [batch, {}])",
            p.display(),
            sizes[0],
            sizes[sizes.len() - 1]
        );
    }
    if let Some(p) = &a.safetensors {
        policy.save_safetensors(p)?;
        println!(
            "wrote        {} (safetensors, float64: layers.<l>.weight [out, in], layers.<l>.bias [out])",
            p.display()
        );
    }
    Ok(())
}
