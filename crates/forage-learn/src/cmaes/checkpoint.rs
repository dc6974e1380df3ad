//! CMA-ES checkpoints: one file = a JSON header line + raw little-endian f64
//! arrays, written atomically; B optionally in a basis file of its own.

use super::{CmaError, CmaEs, CmaMode, CmaOptions, Cov};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};
use std::io::{Read, Write};
use std::path::{Path, PathBuf};

const CHECKPOINT_FORMAT: &str = "forage-cmaes-checkpoint";
/// 1: C and B in full, inline. 2: only C's lower triangle (the part that is
/// maintained; the upper one stays zero), and B optionally in a basis file of
/// its own, which checkpoints share until the next eigendecomposition. At
/// n = 4,803 a checkpoint is then 92 MB instead of 369 MB.
const CHECKPOINT_VERSION: u32 = 2;
const BASIS_FORMAT: &str = "forage-cmaes-basis";

/// The checkpoint's first line.
#[derive(Serialize, Deserialize, Debug, PartialEq)]
pub(super) struct Header {
    format: String,
    pub(super) version: u32,
    mode: CmaMode,
    n: usize,
    lambda: usize,
    seed: u64,
    generation: u64,
    evaluations: u64,
    eigen_generation: u64,
    eigen_count: u64,
    /// σ and best f as raw bits so that they round-trip exactly (f may be ∞).
    sigma_bits: u64,
    best_f_bits: u64,
    /// ChaCha state: key (hex), stream, word position (decimal string, u128).
    rng_seed: String,
    rng_stream: u64,
    rng_word_pos: String,
    /// Names and lengths of the f64 arrays that follow, in order.
    pub(super) arrays: Vec<(String, usize)>,
    /// Where B is, when not among the arrays: a file in the same folder.
    #[serde(default)]
    basis: Option<BasisRef>,
}

/// A checkpoint's reference to its basis file.
#[derive(Serialize, Deserialize, Debug, PartialEq, Clone)]
struct BasisRef {
    /// File name, in the checkpoint's folder.
    file: String,
    /// [`checksum`] of B, so a stale or foreign basis file is detected.
    checksum: String,
}

/// A basis file's first line.
#[derive(Serialize, Deserialize, Debug, PartialEq)]
pub(super) struct BasisHeader {
    format: String,
    n: usize,
    pub(super) checksum: String,
}

/// FNV-1a over the values' bits: cheap next to writing them.
fn checksum(v: &[f64]) -> String {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for x in v {
        h ^= x.to_bits();
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    format!("{h:016x}")
}

/// An array as stored: whole, or the lower triangle (i ≥ j) of a column-major
/// n×n matrix, column by column.
pub(super) enum Stored<'a> {
    Whole(&'a [f64]),
    Lower(&'a [f64], usize),
}

impl Stored<'_> {
    pub(super) fn len(&self) -> usize {
        match self {
            Stored::Whole(v) => v.len(),
            Stored::Lower(_, n) => n * (n + 1) / 2,
        }
    }

    fn for_each_chunk(
        &self,
        f: &mut dyn FnMut(&[f64]) -> std::io::Result<()>,
    ) -> std::io::Result<()> {
        match self {
            Stored::Whole(v) => v.chunks(8192).try_for_each(f),
            Stored::Lower(c, n) => (0..*n).try_for_each(|j| f(&c[j * n + j..(j + 1) * n])),
        }
    }
}

/// Write a header line and arrays to `path` atomically (a temp file in the
/// same folder, synced, then renamed).
pub(super) fn write_arrays_atomic(
    path: &Path,
    header: &str,
    arrays: &[Stored],
) -> Result<(), CmaError> {
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
        _ => PathBuf::from("."),
    };
    let name = path
        .file_name()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default();
    let tmp = dir.join(format!(".{name}.tmp{}", std::process::id()));
    let write = || -> std::io::Result<()> {
        let f = std::fs::File::create(&tmp)?;
        let mut w = std::io::BufWriter::with_capacity(1 << 20, f);
        w.write_all(header.as_bytes())?;
        w.write_all(b"\n")?;
        let mut buf = Vec::with_capacity(1 << 16);
        for a in arrays {
            a.for_each_chunk(&mut |chunk| {
                buf.clear();
                for x in chunk {
                    buf.extend_from_slice(&x.to_le_bytes());
                }
                w.write_all(&buf)
            })?;
        }
        let f = w.into_inner().map_err(|e| e.into_error())?;
        f.sync_all()?;
        drop(f);
        std::fs::rename(&tmp, path)
    };
    write().map_err(|error| {
        let _ = std::fs::remove_file(&tmp);
        CmaError::Io {
            path: path.to_path_buf(),
            error,
        }
    })
}

/// A checkpoint or basis file being read: its header line, then f64 arrays.
pub(super) struct Reader {
    path: PathBuf,
    r: std::io::BufReader<std::fs::File>,
}

impl Reader {
    pub(super) fn open(path: &Path) -> Result<(Reader, Vec<u8>), CmaError> {
        let f = std::fs::File::open(path).map_err(|error| CmaError::Io {
            path: path.to_path_buf(),
            error,
        })?;
        let mut rd = Reader {
            path: path.to_path_buf(),
            r: std::io::BufReader::with_capacity(1 << 20, f),
        };
        let mut line = Vec::new();
        loop {
            let mut byte = [0u8; 1];
            match rd.r.read(&mut byte) {
                Ok(0) => return Err(rd.bad("no header line".into())),
                Ok(_) if byte[0] == b'\n' => break,
                Ok(_) => line.push(byte[0]),
                Err(error) => {
                    return Err(CmaError::Io {
                        path: path.to_path_buf(),
                        error,
                    })
                }
            }
            if line.len() > 1 << 20 {
                return Err(rd.bad("header line longer than 1 MiB".into()));
            }
        }
        Ok((rd, line))
    }

    fn bad(&self, message: String) -> CmaError {
        CmaError::Checkpoint {
            path: self.path.clone(),
            message,
        }
    }

    /// Fill `dst` from the file; NaN is refused.
    fn read_into(&mut self, name: &str, dst: &mut [f64]) -> Result<(), CmaError> {
        let mut buf = vec![0u8; 8 * 8192];
        for chunk in dst.chunks_mut(8192) {
            let bytes = &mut buf[..8 * chunk.len()];
            self.r
                .read_exact(bytes)
                .map_err(|e| self.bad(format!("array {name}: {e} (file truncated?)")))?;
            for (x, b) in chunk.iter_mut().zip(bytes.chunks_exact(8)) {
                *x = f64::from_le_bytes(b.try_into().expect("8 bytes"));
            }
        }
        if let Some(i) = dst.iter().position(|x| x.is_nan()) {
            return Err(self.bad(format!("array {name}[{i}] is NaN")));
        }
        Ok(())
    }

    fn expect_end(&mut self) -> Result<(), CmaError> {
        let mut rest = [0u8; 1];
        if self
            .r
            .read(&mut rest)
            .map_err(|e| self.bad(e.to_string()))?
            != 0
        {
            return Err(self.bad("trailing bytes after the arrays".into()));
        }
        Ok(())
    }
}

impl CmaEs {
    /// The arrays of a checkpoint of `version`, B among them if `inline_basis`.
    pub(super) fn stored(
        &self,
        version: u32,
        inline_basis: bool,
    ) -> Vec<(&'static str, Stored<'_>)> {
        let mut a = vec![
            ("mean", Stored::Whole(&self.mean)),
            ("ps", Stored::Whole(&self.ps)),
            ("pc", Stored::Whole(&self.pc)),
            ("best_x", Stored::Whole(&self.best_x)),
        ];
        match &self.cov {
            Cov::Full { c, b, d } => {
                if version == 1 {
                    a.push(("C", Stored::Whole(c)));
                } else {
                    a.push(("C_lower", Stored::Lower(c, self.params.n)));
                }
                if inline_basis {
                    a.push(("B", Stored::Whole(b)));
                }
                a.push(("D", Stored::Whole(d)));
            }
            Cov::Sep { c, d } => {
                a.push(("C_diag", Stored::Whole(c)));
                a.push(("D", Stored::Whole(d)));
            }
        }
        a
    }

    /// Writes the full state atomically (temp file in the same directory,
    /// then rename). Only between generations: after `tell`, before `ask`.
    pub fn save(&self, path: impl AsRef<Path>) -> Result<(), CmaError> {
        self.save_with_basis(path, None::<&Path>)
    }

    /// Like [`CmaEs::save`], but with full covariance the eigenbasis B goes to
    /// `basis` (a file in the same folder), which is only rewritten when B has
    /// changed since it was written: B changes only at an eigendecomposition,
    /// so consecutive checkpoints share one basis file. Delete a basis file
    /// only once no kept checkpoint names it.
    pub fn save_with_basis(
        &self,
        path: impl AsRef<Path>,
        basis: Option<impl AsRef<Path>>,
    ) -> Result<(), CmaError> {
        let path = path.as_ref();
        if self.pending.is_some() {
            return Err(CmaError::Invalid(
                "save between ask and tell: checkpoint after tell".into(),
            ));
        }
        let basis_ref = match (&self.cov, basis) {
            (Cov::Full { b, .. }, Some(bp)) => Some(self.write_basis(path, bp.as_ref(), b)?),
            _ => None,
        };
        let arrays = self.stored(CHECKPOINT_VERSION, basis_ref.is_none());
        let header = Header {
            format: CHECKPOINT_FORMAT.into(),
            version: CHECKPOINT_VERSION,
            mode: self.mode,
            n: self.params.n,
            lambda: self.params.lambda,
            seed: self.seed,
            generation: self.generation,
            evaluations: self.evaluations,
            eigen_generation: self.eigen_generation,
            eigen_count: self.eigen_count,
            sigma_bits: self.sigma.to_bits(),
            best_f_bits: self.best_f.to_bits(),
            rng_seed: self
                .rng
                .get_seed()
                .iter()
                .map(|b| format!("{b:02x}"))
                .collect(),
            rng_stream: self.rng.get_stream(),
            rng_word_pos: self.rng.get_word_pos().to_string(),
            arrays: arrays
                .iter()
                .map(|(k, v)| (k.to_string(), v.len()))
                .collect(),
            basis: basis_ref,
        };
        let h = serde_json::to_string(&header).map_err(|e| CmaError::Invalid(e.to_string()))?;
        let data: Vec<Stored> = arrays.into_iter().map(|(_, v)| v).collect();
        write_arrays_atomic(path, &h, &data)
    }

    /// Make `bp` hold B (unless it already does) and return the reference to it.
    fn write_basis(&self, path: &Path, bp: &Path, b: &[f64]) -> Result<BasisRef, CmaError> {
        let folder = |p: &Path| p.parent().map(Path::to_path_buf).unwrap_or_default();
        let file = bp.file_name().map(|s| s.to_string_lossy().into_owned());
        let file = match file {
            Some(f) if folder(bp) == folder(path) => f,
            _ => {
                return Err(CmaError::Invalid(format!(
                    "basis file {} must be in the checkpoint's folder",
                    bp.display()
                )))
            }
        };
        let sum = checksum(b);
        let header = serde_json::to_string(&BasisHeader {
            format: BASIS_FORMAT.into(),
            n: self.params.n,
            checksum: sum.clone(),
        })
        .map_err(|e| CmaError::Invalid(e.to_string()))?;
        // Already there if its header line is ours and its length is right
        // (loading checks the data against the checksum).
        let expected_len = (header.len() + 1 + 8 * b.len()) as u64;
        let current = Reader::open(bp).is_ok_and(|(_, line)| line == header.as_bytes())
            && std::fs::metadata(bp).is_ok_and(|m| m.len() == expected_len);
        if !current {
            write_arrays_atomic(bp, &header, &[Stored::Whole(b)])?;
        }
        Ok(BasisRef {
            file,
            checksum: sum,
        })
    }

    /// Reads a checkpoint written by [`CmaEs::save`] or
    /// [`CmaEs::save_with_basis`] (version 1 or 2); continuing from it gives
    /// bit-identical results to a run that never stopped.
    pub fn load(path: impl AsRef<Path>) -> Result<CmaEs, CmaError> {
        let path = path.as_ref();
        let (mut rd, line) = Reader::open(path)?;
        let h: Header =
            serde_json::from_slice(&line).map_err(|e| rd.bad(format!("header: {e}")))?;
        if h.format != CHECKPOINT_FORMAT {
            return Err(rd.bad(format!(
                "format {:?}, expected {CHECKPOINT_FORMAT:?}",
                h.format
            )));
        }
        if h.version != 1 && h.version != CHECKPOINT_VERSION {
            return Err(rd.bad(format!(
                "version {}, this build reads 1 and {CHECKPOINT_VERSION}",
                h.version
            )));
        }
        if h.version == 1 && h.basis.is_some() {
            return Err(rd.bad("a version-1 checkpoint has no basis file".into()));
        }
        let (n, lambda) = (h.n, h.lambda);
        if n == 0 || lambda < 2 {
            return Err(rd.bad(format!("n = {n}, lambda = {lambda}")));
        }
        let mut s = CmaEs::new(
            vec![0.0; n],
            1.0,
            CmaOptions {
                popsize: Some(lambda),
                mode: h.mode,
                seed: h.seed,
            },
        )
        .map_err(|e| rd.bad(e.to_string()))?;
        if h.basis.is_some() && h.mode != CmaMode::Full {
            return Err(rd.bad("a basis file, but the mode is not full".into()));
        }
        let expected: Vec<(String, usize)> = s
            .stored(h.version, h.basis.is_none())
            .iter()
            .map(|(k, v)| (k.to_string(), v.len()))
            .collect();
        if h.arrays != expected {
            return Err(rd.bad(format!(
                "arrays {:?} do not match n = {n}, mode {:?} (expected {:?})",
                h.arrays, h.mode, expected
            )));
        }
        rd.read_into("mean", &mut s.mean)?;
        rd.read_into("ps", &mut s.ps)?;
        rd.read_into("pc", &mut s.pc)?;
        rd.read_into("best_x", &mut s.best_x)?;
        match &mut s.cov {
            Cov::Full { c, b, d } => {
                if h.version == 1 {
                    rd.read_into("C", c)?;
                } else {
                    // The upper triangle stays as `new` left it: zero, as in
                    // a run that never stopped.
                    for j in 0..n {
                        rd.read_into("C_lower", &mut c[j * n + j..(j + 1) * n])?;
                    }
                }
                match &h.basis {
                    None => rd.read_into("B", b)?,
                    Some(r) => read_basis(path, r, n, b)?,
                }
                rd.read_into("D", d)?;
            }
            Cov::Sep { c, d } => {
                rd.read_into("C_diag", c)?;
                rd.read_into("D", d)?;
            }
        }
        rd.expect_end()?;
        let bad = |m: String| rd.bad(m);
        let seed_bytes: Vec<u8> = (0..h.rng_seed.len() / 2)
            .map(|i| u8::from_str_radix(&h.rng_seed[2 * i..2 * i + 2], 16))
            .collect::<Result<_, _>>()
            .map_err(|e| bad(format!("rng_seed: {e}")))?;
        let key: [u8; 32] = seed_bytes
            .try_into()
            .map_err(|_| bad("rng_seed: expected 64 hex digits".into()))?;
        let word_pos: u128 = h
            .rng_word_pos
            .parse()
            .map_err(|e| bad(format!("rng_word_pos: {e}")))?;
        let mut rng = ChaCha8Rng::from_seed(key);
        rng.set_stream(h.rng_stream);
        rng.set_word_pos(word_pos);
        s.rng = rng;
        s.sigma = f64::from_bits(h.sigma_bits);
        if !(s.sigma.is_finite() && s.sigma > 0.0) {
            return Err(bad(format!("sigma = {}", s.sigma)));
        }
        s.best_f = f64::from_bits(h.best_f_bits);
        s.generation = h.generation;
        s.evaluations = h.evaluations;
        s.eigen_generation = h.eigen_generation;
        s.eigen_count = h.eigen_count;
        if s.eigen_generation > s.generation {
            return Err(bad("eigen_generation is after generation".into()));
        }
        Ok(s)
    }
}

/// Read the basis file a checkpoint names into `b`, checking it is that one.
fn read_basis(ckpt: &Path, r: &BasisRef, n: usize, b: &mut [f64]) -> Result<(), CmaError> {
    let bp = ckpt.parent().unwrap_or(Path::new("")).join(&r.file);
    let (mut rd, line) = Reader::open(&bp)?;
    let h: BasisHeader =
        serde_json::from_slice(&line).map_err(|e| rd.bad(format!("basis header: {e}")))?;
    if h.format != BASIS_FORMAT || h.n != n {
        return Err(rd.bad(format!(
            "format {:?}, n = {}: expected {BASIS_FORMAT:?}, n = {n}",
            h.format, h.n
        )));
    }
    if h.checksum != r.checksum {
        return Err(rd.bad(format!(
            "basis checksum {}, but {} expects {}",
            h.checksum,
            ckpt.display(),
            r.checksum
        )));
    }
    rd.read_into("B", b)?;
    rd.expect_end()?;
    if checksum(b) != r.checksum {
        return Err(rd.bad("the basis data do not match its checksum (corrupt file)".into()));
    }
    Ok(())
}
