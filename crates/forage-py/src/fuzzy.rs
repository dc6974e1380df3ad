//! The Takagi–Sugeno engine, read from FLL and evaluated in batches.
use std::path::Path;

use forage_env::fuzzy::Engine as Inner;
use numpy::{PyArray1, PyArray2, PyArrayMethods, PyReadonlyArrayDyn, PyUntypedArrayMethods};
use pyo3::prelude::*;

use crate::err;

/// A fuzzy engine (the Rust half of `forage.fuzzy.Engine`).
#[pyclass(module = "forage._forage", frozen)]
pub struct Engine {
    inner: Inner,
}

#[pymethods]
impl Engine {
    /// Read an engine from FLL text, or from the file `source` names when it has
    /// no line break; refuses a rule base that cannot compute its outputs.
    #[staticmethod]
    fn from_fll(source: &str) -> PyResult<Engine> {
        let inner = if source.contains('\n') {
            let e = Inner::from_fll(source).map_err(|e| err(format!("FLL text: {e}")))?;
            e.check_ready().map_err(|e| err(format!("FLL text: {e}")))?;
            e
        } else {
            forage_env::fuzzy::load_ready_engine(Path::new(source))
                .map_err(|e| err(e.to_string()))?
        };
        Ok(Engine { inner })
    }

    /// Input variable names, in column order.
    #[getter]
    fn inputs(&self) -> Vec<String> {
        self.inner
            .inputs()
            .iter()
            .map(|v| v.name().to_string())
            .collect()
    }

    /// Output variable names, in column order.
    #[getter]
    fn outputs(&self) -> Vec<String> {
        self.inner
            .outputs()
            .iter()
            .map(|v| v.name().to_string())
            .collect()
    }

    /// The engine as FLL text.
    fn to_fll(&self) -> String {
        self.inner.to_fll()
    }

    /// Evaluate rows of inputs (n, inputs) → (n, outputs), in row order (so
    /// `lock-previous` sees the previous row), with the GIL released. NaN and
    /// infinite inputs are refused unless `allow_nan`; `strict` also refuses
    /// inputs outside their variable's range.
    #[pyo3(signature = (inputs, allow_nan=false, strict=false))]
    fn evaluate<'py>(
        &self,
        py: Python<'py>,
        inputs: PyReadonlyArrayDyn<'py, f64>,
        allow_nan: bool,
        strict: bool,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let ni = self.inner.n_inputs();
        let no = self.inner.n_outputs();
        let shape = inputs.shape().to_vec();
        let rows = match shape[..] {
            [r, c] if c == ni => r,
            _ => {
                return Err(err(format!(
                    "inputs have shape {shape:?}: expected (rows, {ni}) for inputs {:?}",
                    self.inputs()
                )))
            }
        };
        let x = inputs.as_slice().map_err(err)?;
        if !allow_nan {
            if let Some(k) = x.iter().position(|v| !v.is_finite()) {
                return Err(err(format!(
                    "inputs[{}][{}] ({}) = {}: not a finite number (allow_nan=True evaluates it as fuzzylite does)",
                    k / ni,
                    k % ni,
                    self.inner.inputs()[k % ni].name(),
                    x[k]
                )));
            }
        }
        let engine = &self.inner;
        let out: Result<Vec<f64>, String> = py.detach(|| {
            let mut s = engine.scratch();
            let mut out = vec![0.0; rows * no];
            for (r, (xi, yi)) in x
                .chunks(ni.max(1))
                .zip(out.chunks_mut(no.max(1)))
                .enumerate()
            {
                if strict {
                    engine
                        .process_strict(&mut s, xi, yi)
                        .map_err(|e| format!("row {r}: {e}"))?;
                } else {
                    engine.process(&mut s, xi, yi);
                }
            }
            Ok(out)
        });
        PyArray1::from_vec(py, out.map_err(err)?).reshape([rows, no])
    }
}
