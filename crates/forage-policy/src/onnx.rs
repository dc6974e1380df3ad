//! The policy as a standard ONNX model (issue #21): what a robot, ARGoS, ROS or
//! any ONNX runtime loads to run a trained policy without forage.
//!
//! The graph computes exactly what [`crate::PolicyFile`]'s network does, in
//! `float32`: input `obs` of shape `[batch, 6]`, the optional observation
//! normalisation (`Sub`, `Div`, `Clip`), then per layer `Gemm` (with `transB =
//! 1`, the weights stored `(out, in)` as in the policy file) and `Tanh` where
//! the layer has it; output `action` of shape `[batch, 3]`, the raw network
//! output (the environment clips it to [−1, 1]). Opset 17 of the default domain,
//! IR version 8. Layout and names: docs/POLICY.md.
//!
//! No maintained crate writes ONNX from Rust without pulling in a whole
//! inference engine, so the few messages of `onnx.proto` the graph needs are
//! declared here with prost's derive, with the field numbers of `onnx.proto`.

use crate::file::{PolicyError, PolicyFile};
use prost::Message;

/// The ONNX operator set the graph is written against (default domain).
pub const ONNX_OPSET: i64 = 17;
/// The ONNX IR version written (IR 8 is the one of opset 17).
pub const ONNX_IR_VERSION: i64 = 8;
/// Name of the graph input, `float32[batch, obs_dim]`.
pub const ONNX_INPUT: &str = "obs";
/// Name of the graph output, `float32[batch, act_dim]`.
pub const ONNX_OUTPUT: &str = "action";

/// The messages of `onnx.proto` the exported graph uses, with its field numbers.
/// Only the fields forage writes are declared (a reader skips none: protobuf
/// messages are forward compatible).
pub mod proto {
    /// `TensorProto.DataType.FLOAT`.
    pub const FLOAT: i32 = 1;
    /// `AttributeProto.AttributeType.INT`.
    pub const ATTR_INT: i32 = 2;

    /// `ModelProto`: the file.
    #[derive(Clone, PartialEq, prost::Message)]
    pub struct ModelProto {
        /// IR version.
        #[prost(int64, tag = "1")]
        pub ir_version: i64,
        /// Name of the tool that wrote the model.
        #[prost(string, tag = "2")]
        pub producer_name: String,
        /// Its version.
        #[prost(string, tag = "3")]
        pub producer_version: String,
        /// Reverse-DNS-like namespace of the model.
        #[prost(string, tag = "4")]
        pub domain: String,
        /// Version of the model.
        #[prost(int64, tag = "5")]
        pub model_version: i64,
        /// Human-readable description.
        #[prost(string, tag = "6")]
        pub doc_string: String,
        /// The graph.
        #[prost(message, optional, tag = "7")]
        pub graph: Option<GraphProto>,
        /// Operator sets used.
        #[prost(message, repeated, tag = "8")]
        pub opset_import: Vec<OperatorSetIdProto>,
        /// Free key–value metadata.
        #[prost(message, repeated, tag = "14")]
        pub metadata_props: Vec<StringStringEntryProto>,
    }

    /// `OperatorSetIdProto`.
    #[derive(Clone, PartialEq, prost::Message)]
    pub struct OperatorSetIdProto {
        /// Domain ("" = the default ONNX domain).
        #[prost(string, tag = "1")]
        pub domain: String,
        /// Opset version.
        #[prost(int64, tag = "2")]
        pub version: i64,
    }

    /// `StringStringEntryProto`.
    #[derive(Clone, PartialEq, prost::Message)]
    pub struct StringStringEntryProto {
        /// Key.
        #[prost(string, tag = "1")]
        pub key: String,
        /// Value.
        #[prost(string, tag = "2")]
        pub value: String,
    }

    /// `GraphProto`.
    #[derive(Clone, PartialEq, prost::Message)]
    pub struct GraphProto {
        /// Nodes in topological order.
        #[prost(message, repeated, tag = "1")]
        pub node: Vec<NodeProto>,
        /// Graph name.
        #[prost(string, tag = "2")]
        pub name: String,
        /// Constant tensors (the weights).
        #[prost(message, repeated, tag = "5")]
        pub initializer: Vec<TensorProto>,
        /// Description.
        #[prost(string, tag = "10")]
        pub doc_string: String,
        /// Graph inputs.
        #[prost(message, repeated, tag = "11")]
        pub input: Vec<ValueInfoProto>,
        /// Graph outputs.
        #[prost(message, repeated, tag = "12")]
        pub output: Vec<ValueInfoProto>,
    }

    /// `NodeProto`: one operator application.
    #[derive(Clone, PartialEq, prost::Message)]
    pub struct NodeProto {
        /// Input value names.
        #[prost(string, repeated, tag = "1")]
        pub input: Vec<String>,
        /// Output value names.
        #[prost(string, repeated, tag = "2")]
        pub output: Vec<String>,
        /// Node name.
        #[prost(string, tag = "3")]
        pub name: String,
        /// Operator, e.g. "Gemm".
        #[prost(string, tag = "4")]
        pub op_type: String,
        /// Attributes.
        #[prost(message, repeated, tag = "5")]
        pub attribute: Vec<AttributeProto>,
    }

    /// `AttributeProto` (integer attributes only: `Gemm`'s `transB`).
    #[derive(Clone, PartialEq, prost::Message)]
    pub struct AttributeProto {
        /// Attribute name.
        #[prost(string, tag = "1")]
        pub name: String,
        /// Integer value.
        #[prost(int64, tag = "3")]
        pub i: i64,
        /// `AttributeType` ([`ATTR_INT`]).
        #[prost(int32, tag = "20")]
        pub r#type: i32,
    }

    /// `TensorProto` with its data as little-endian `raw_data`.
    #[derive(Clone, PartialEq, prost::Message)]
    pub struct TensorProto {
        /// Shape.
        #[prost(int64, repeated, tag = "1")]
        pub dims: Vec<i64>,
        /// Element type ([`FLOAT`]).
        #[prost(int32, tag = "2")]
        pub data_type: i32,
        /// Name (the value name nodes refer to).
        #[prost(string, tag = "8")]
        pub name: String,
        /// The elements, little-endian, row-major.
        #[prost(bytes = "vec", tag = "9")]
        pub raw_data: Vec<u8>,
    }

    /// `ValueInfoProto`: a graph input or output.
    #[derive(Clone, PartialEq, prost::Message)]
    pub struct ValueInfoProto {
        /// Value name.
        #[prost(string, tag = "1")]
        pub name: String,
        /// Its type.
        #[prost(message, optional, tag = "2")]
        pub r#type: Option<TypeProto>,
        /// Description.
        #[prost(string, tag = "3")]
        pub doc_string: String,
    }

    /// `TypeProto` (tensor types only).
    #[derive(Clone, PartialEq, prost::Message)]
    pub struct TypeProto {
        /// `tensor_type`, the one member of the `value` oneof used here.
        #[prost(message, optional, tag = "1")]
        pub tensor_type: Option<TensorTypeProto>,
    }

    /// `TypeProto.Tensor`.
    #[derive(Clone, PartialEq, prost::Message)]
    pub struct TensorTypeProto {
        /// Element type ([`FLOAT`]).
        #[prost(int32, tag = "1")]
        pub elem_type: i32,
        /// Shape.
        #[prost(message, optional, tag = "2")]
        pub shape: Option<TensorShapeProto>,
    }

    /// `TensorShapeProto`.
    #[derive(Clone, PartialEq, prost::Message)]
    pub struct TensorShapeProto {
        /// Dimensions.
        #[prost(message, repeated, tag = "1")]
        pub dim: Vec<Dimension>,
    }

    /// `TensorShapeProto.Dimension`: a fixed size or a symbolic name.
    #[derive(Clone, PartialEq, prost::Message)]
    pub struct Dimension {
        /// `dim_value` / `dim_param`.
        #[prost(oneof = "DimValue", tags = "1, 2")]
        pub value: Option<DimValue>,
    }

    /// The `value` oneof of [`Dimension`].
    #[derive(Clone, PartialEq, prost::Oneof)]
    pub enum DimValue {
        /// A fixed size.
        #[prost(int64, tag = "1")]
        DimValue(i64),
        /// A symbolic size, e.g. "batch".
        #[prost(string, tag = "2")]
        DimParam(String),
    }
}

use proto::*;

fn f32_tensor(name: &str, dims: &[usize], values: &[f64]) -> TensorProto {
    TensorProto {
        dims: dims.iter().map(|&d| d as i64).collect(),
        data_type: FLOAT,
        name: name.to_string(),
        // Rounding to the nearest float32 is the export's one approximation.
        raw_data: values
            .iter()
            .flat_map(|&v| (v as f32).to_le_bytes())
            .collect(),
    }
}

fn value_info(name: &str, width: usize, doc: &str) -> ValueInfoProto {
    ValueInfoProto {
        name: name.to_string(),
        r#type: Some(TypeProto {
            tensor_type: Some(TensorTypeProto {
                elem_type: FLOAT,
                shape: Some(TensorShapeProto {
                    dim: vec![
                        Dimension {
                            value: Some(DimValue::DimParam("batch".into())),
                        },
                        Dimension {
                            value: Some(DimValue::DimValue(width as i64)),
                        },
                    ],
                }),
            }),
        }),
        doc_string: doc.to_string(),
    }
}

fn node(op: &str, inputs: &[&str], output: &str) -> NodeProto {
    NodeProto {
        input: inputs.iter().map(|s| s.to_string()).collect(),
        output: vec![output.to_string()],
        name: format!("{op}:{output}"),
        op_type: op.to_string(),
        attribute: Vec::new(),
    }
}

impl PolicyFile {
    /// The ONNX model of this policy (see the module docs), serialised.
    pub fn to_onnx(&self) -> Result<Vec<u8>, PolicyError> {
        Ok(self.onnx_model()?.encode_to_vec())
    }

    /// The ONNX model of this policy as protobuf messages.
    pub fn onnx_model(&self) -> Result<ModelProto, PolicyError> {
        self.validate(std::path::Path::new(""))?;
        let sizes = &self.arch.sizes;
        let (n_in, n_out) = (sizes[0], sizes[sizes.len() - 1]);
        let mut init = Vec::new();
        let mut nodes = Vec::new();
        let mut x = ONNX_INPUT.to_string();
        if let Some(n) = &self.obs_norm {
            init.push(f32_tensor("obs_norm.mean", &[n_in], &n.mean));
            init.push(f32_tensor("obs_norm.std", &[n_in], &n.std));
            nodes.push(node("Sub", &[&x, "obs_norm.mean"], "obs_centred"));
            nodes.push(node(
                "Div",
                &["obs_centred", "obs_norm.std"],
                "obs_normalised",
            ));
            x = "obs_normalised".into();
            if let Some(c) = n.clip {
                init.push(f32_tensor("obs_norm.clip_min", &[], &[-c]));
                init.push(f32_tensor("obs_norm.clip_max", &[], &[c]));
                nodes.push(node(
                    "Clip",
                    &[&x, "obs_norm.clip_min", "obs_norm.clip_max"],
                    "obs_clipped",
                ));
                x = "obs_clipped".into();
            }
        }
        let layers = self.layer_tensors();
        let last = layers.len() - 1;
        for (l, t) in layers.iter().enumerate() {
            let (w, b) = (format!("layers.{l}.weight"), format!("layers.{l}.bias"));
            init.push(f32_tensor(&w, &[t.outputs, t.inputs], t.weight));
            init.push(f32_tensor(&b, &[t.outputs], t.bias));
            let tanh = t.activation == "tanh";
            let lin = if l == last && !tanh {
                ONNX_OUTPUT.to_string()
            } else {
                format!("layers.{l}.linear")
            };
            let mut gemm = node("Gemm", &[&x, &w, &b], &lin);
            gemm.attribute.push(AttributeProto {
                name: "transB".into(),
                i: 1,
                r#type: ATTR_INT,
            });
            nodes.push(gemm);
            x = lin;
            if tanh {
                let out = if l == last {
                    ONNX_OUTPUT.to_string()
                } else {
                    format!("layers.{l}.tanh")
                };
                nodes.push(node("Tanh", &[&x], &out));
                x = out;
            }
        }
        let meta = |k: &str, v: String| StringStringEntryProto {
            key: k.to_string(),
            value: v,
        };
        Ok(ModelProto {
            ir_version: ONNX_IR_VERSION,
            producer_name: "forage".into(),
            producer_version: env!("CARGO_PKG_VERSION").into(),
            domain: "forage".into(),
            model_version: 1,
            doc_string: "forage formation policy: obs (formation→box distance and bearing, \
                         box→goal distance and direction, rotation, scale; docs/TRACE.md) → \
                         raw action (translation, rotation, scale; clip to [-1, 1])"
                .into(),
            graph: Some(GraphProto {
                node: nodes,
                name: "forage_policy".into(),
                initializer: init,
                doc_string: format!("MLP {sizes:?}, activations {:?}", self.arch.activations),
                input: vec![value_info(
                    ONNX_INPUT,
                    n_in,
                    &format!("observation, float32[batch, {n_in}]"),
                )],
                output: vec![value_info(
                    ONNX_OUTPUT,
                    n_out,
                    "raw action before the environment's clip to [-1, 1]",
                )],
            }),
            opset_import: vec![OperatorSetIdProto {
                domain: String::new(),
                version: ONNX_OPSET,
            }],
            metadata_props: vec![
                meta("forage.format", self.format.clone()),
                meta("forage.version", self.version.to_string()),
                meta("forage.metadata", self.metadata.to_string()),
            ],
        })
    }

    /// Writes [`PolicyFile::to_onnx`] to `path` atomically.
    pub fn save_onnx(&self, path: impl AsRef<std::path::Path>) -> Result<(), PolicyError> {
        let path = path.as_ref();
        let bytes = self.to_onnx()?;
        crate::write_atomic(path, &bytes).map_err(|error| PolicyError::Io {
            path: path.to_path_buf(),
            error,
        })
    }
}
