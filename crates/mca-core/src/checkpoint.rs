//! Checkpoints: complete, versioned binary snapshots of a run, written atomically.
//!
//! A checkpoint holds everything the run needs to continue bitwise as if it had never stopped:
//! automata, pairs with their whole history (reference state, bonded fraction, weld work,
//! tangential history), plastic state, temperatures, tool pose and clock, counters, records and
//! the scene parameters. Nothing is recomputed on restore that could round differently.
//!
//! # File format (version [`FORMAT_VERSION`])
//!
//! All integers little-endian.
//!
//! | bytes | content |
//! |---|---|
//! | 8 | magic `MCACKPT\0` |
//! | 4 | format version (u32) |
//! | 4 + n | kind: what the snapshot holds (`Simulation<D2>`, `Weld<D3>`, ...), UTF-8 |
//! | 4 + n | producer: the library that wrote it (`mca-core 0.1.0`), UTF-8 |
//! | 8 | payload length in bytes (u64) |
//! | payload | the state, encoded by [`Codec`] |
//! | 8 | FNV-1a 64-bit hash of the payload |
//!
//! Payload encoding: fixed-width integers, `usize` as u64, `f64` as its IEEE-754 bits (exact),
//! `bool` as one byte 0/1, strings as a u32 length and UTF-8 bytes, sequences as a u64 length and
//! their items, options and enums as a one-byte tag and their fields, structs as their fields in
//! declaration order. A file of another format version is refused with
//! [`McaError::CheckpointVersion`] naming both versions; a truncated or corrupted file (wrong
//! length, hash, tag, or a length larger than the file) with [`McaError::Checkpoint`] — never
//! misread.
//!
//! # Atomic writes
//!
//! [`write_atomic`] writes `name.tmp`, flushes it to disk, renames it over `name` and flushes the
//! directory: a process killed at any instant leaves either the previous checkpoint or the new
//! one, never a half-written file under the checkpoint's name. [`CheckpointDir`] keeps the last
//! few checkpoints of a run and finds the newest complete one.

use crate::error::{McaError, Result};
use std::io::Write;
use std::path::{Path, PathBuf};

/// The format version this build writes and reads.
pub const FORMAT_VERSION: u32 = 6;
/// The first eight bytes of every checkpoint.
pub const MAGIC: &[u8; 8] = b"MCACKPT\0";

/// Collects an encoded payload.
#[derive(Default, Debug, Clone)]
pub struct Writer {
    buf: Vec<u8>,
}

impl Writer {
    /// An empty payload.
    pub fn new() -> Self {
        Self::default()
    }
    /// Append raw bytes.
    pub fn bytes(&mut self, b: &[u8]) {
        self.buf.extend_from_slice(b);
    }
    /// The payload so far.
    pub fn as_bytes(&self) -> &[u8] {
        &self.buf
    }
    /// Wrap the payload into a complete checkpoint of `kind` (see the module docs).
    pub fn finish(self, kind: &str) -> Vec<u8> {
        let mut out = Vec::with_capacity(self.buf.len() + 64 + kind.len());
        out.extend_from_slice(MAGIC);
        out.extend_from_slice(&FORMAT_VERSION.to_le_bytes());
        for s in [kind, &producer()] {
            out.extend_from_slice(&(s.len() as u32).to_le_bytes());
            out.extend_from_slice(s.as_bytes());
        }
        out.extend_from_slice(&(self.buf.len() as u64).to_le_bytes());
        out.extend_from_slice(&self.buf);
        out.extend_from_slice(&fnv1a(&self.buf).to_le_bytes());
        out
    }
}

fn producer() -> String {
    format!("mca-core {}", env!("CARGO_PKG_VERSION"))
}

/// FNV-1a, 64 bit: detects truncation and corruption of a payload (not an attack).
pub fn fnv1a(data: &[u8]) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for &b in data {
        h ^= b as u64;
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    h
}

/// Reads an encoded payload.
#[derive(Debug, Clone)]
pub struct Reader<'a> {
    data: &'a [u8],
    pos: usize,
    path: String,
}

impl<'a> Reader<'a> {
    /// A reader of a bare payload (no header); `path` names it in messages.
    pub fn payload(data: &'a [u8], path: &str) -> Self {
        Reader {
            data,
            pos: 0,
            path: path.to_string(),
        }
    }

    /// Open a complete checkpoint: check the magic, the format version, the kind, the length and
    /// the hash; return a reader of its payload. `path` names the file in messages.
    pub fn open(bytes: &'a [u8], kind: &str, path: &str) -> Result<Self> {
        let mut head = Reader::payload(bytes, path);
        let magic = head
            .take(8)
            .map_err(|_| head.bad("not an mca checkpoint (too short)"))?;
        if magic != MAGIC {
            return Err(head.bad("not an mca checkpoint (wrong magic bytes)"));
        }
        let version = u32::get(&mut head)?;
        let found_kind = if version == FORMAT_VERSION {
            String::get(&mut head)?
        } else {
            String::new()
        };
        let producer = if version == FORMAT_VERSION {
            String::get(&mut head)?
        } else {
            // Another version may lay its header out differently: read the producer only if it
            // looks like this version's.
            String::get(&mut head)
                .and_then(|_| String::get(&mut head))
                .unwrap_or_else(|_| "an unknown version".into())
        };
        if version != FORMAT_VERSION {
            return Err(McaError::CheckpointVersion {
                path: path.into(),
                found: version,
                supported: FORMAT_VERSION,
                producer,
            });
        }
        if found_kind != kind {
            return Err(head.bad(&format!(
                "holds a {found_kind}, not a {kind} (written by {producer})"
            )));
        }
        let len = u64::get(&mut head)? as usize;
        let rest = bytes.len() - head.pos;
        if rest != len.saturating_add(8) {
            return Err(head.bad(&format!(
                "truncated or padded: the header announces {len} payload bytes, the file has {} \
                 after the header (an interrupted copy?)",
                rest.saturating_sub(8)
            )));
        }
        let payload = &bytes[head.pos..head.pos + len];
        let mut tail = [0u8; 8];
        tail.copy_from_slice(&bytes[head.pos + len..]);
        if fnv1a(payload) != u64::from_le_bytes(tail) {
            return Err(head.bad("corrupted: the payload's hash does not match"));
        }
        Ok(Reader::payload(payload, path))
    }

    /// An error naming the file and the byte offset.
    pub fn bad(&self, message: &str) -> McaError {
        McaError::Checkpoint {
            path: self.path.clone(),
            message: format!("{message} (at byte {} of the payload)", self.pos),
        }
    }

    /// The next `n` bytes.
    pub fn take(&mut self, n: usize) -> Result<&'a [u8]> {
        if n > self.data.len() - self.pos {
            return Err(self.bad(&format!(
                "truncated: {n} more bytes needed, {} left",
                self.data.len() - self.pos
            )));
        }
        let s = &self.data[self.pos..self.pos + n];
        self.pos += n;
        Ok(s)
    }

    /// Bytes not read yet.
    pub fn remaining(&self) -> usize {
        self.data.len() - self.pos
    }

    /// Refuse trailing bytes after the last field (a payload of another layout).
    pub fn finish(self) -> Result<()> {
        if self.remaining() != 0 {
            return Err(self.bad(&format!(
                "{} bytes left after the last field: the layout does not match",
                self.remaining()
            )));
        }
        Ok(())
    }
}

/// Exact binary encoding of a value into a checkpoint payload.
pub trait Codec: Sized {
    /// Append `self`.
    fn put(&self, w: &mut Writer);
    /// Read a value written by `put`.
    fn get(r: &mut Reader<'_>) -> Result<Self>;
}

macro_rules! int_codec {
    ($($t:ty),*) => {$(
        impl Codec for $t {
            fn put(&self, w: &mut Writer) {
                w.bytes(&self.to_le_bytes());
            }
            fn get(r: &mut Reader<'_>) -> Result<Self> {
                let b = r.take(std::mem::size_of::<$t>())?;
                Ok(<$t>::from_le_bytes(b.try_into().expect("length checked")))
            }
        }
    )*};
}
int_codec!(u8, u16, u32, u64, i32, i64);

impl Codec for usize {
    fn put(&self, w: &mut Writer) {
        (*self as u64).put(w);
    }
    fn get(r: &mut Reader<'_>) -> Result<Self> {
        let v = u64::get(r)?;
        usize::try_from(v).map_err(|_| r.bad("an index does not fit this machine"))
    }
}

impl Codec for f64 {
    fn put(&self, w: &mut Writer) {
        self.to_bits().put(w);
    }
    fn get(r: &mut Reader<'_>) -> Result<Self> {
        Ok(f64::from_bits(u64::get(r)?))
    }
}

impl Codec for bool {
    fn put(&self, w: &mut Writer) {
        (*self as u8).put(w);
    }
    fn get(r: &mut Reader<'_>) -> Result<Self> {
        match u8::get(r)? {
            0 => Ok(false),
            1 => Ok(true),
            b => Err(r.bad(&format!("a boolean byte is {b}"))),
        }
    }
}

impl Codec for String {
    fn put(&self, w: &mut Writer) {
        (self.len() as u32).put(w);
        w.bytes(self.as_bytes());
    }
    fn get(r: &mut Reader<'_>) -> Result<Self> {
        let n = u32::get(r)? as usize;
        let b = r.take(n)?;
        String::from_utf8(b.to_vec()).map_err(|_| r.bad("a string is not UTF-8"))
    }
}

impl<T: Codec> Codec for Vec<T> {
    fn put(&self, w: &mut Writer) {
        self.len().put(w);
        for x in self {
            x.put(w);
        }
    }
    fn get(r: &mut Reader<'_>) -> Result<Self> {
        let n = usize::get(r)?;
        // Every item takes at least one byte: a larger count is corruption, refused before
        // allocating.
        if n > r.remaining() && std::mem::size_of::<T>() > 0 {
            return Err(r.bad(&format!(
                "a sequence of {n} items is longer than the {} bytes left",
                r.remaining()
            )));
        }
        let mut v = Vec::with_capacity(n);
        for _ in 0..n {
            v.push(T::get(r)?);
        }
        Ok(v)
    }
}

impl<T: Codec> Codec for Option<T> {
    fn put(&self, w: &mut Writer) {
        match self {
            None => 0u8.put(w),
            Some(x) => {
                1u8.put(w);
                x.put(w);
            }
        }
    }
    fn get(r: &mut Reader<'_>) -> Result<Self> {
        match u8::get(r)? {
            0 => Ok(None),
            1 => Ok(Some(T::get(r)?)),
            b => Err(r.bad(&format!("an option tag is {b}"))),
        }
    }
}

impl<T: Codec, const N: usize> Codec for [T; N] {
    fn put(&self, w: &mut Writer) {
        for x in self {
            x.put(w);
        }
    }
    fn get(r: &mut Reader<'_>) -> Result<Self> {
        let mut v = Vec::with_capacity(N);
        for _ in 0..N {
            v.push(T::get(r)?);
        }
        v.try_into()
            .map_err(|_| r.bad("array length (cannot happen)"))
    }
}

/// A map as its entries sorted by key, so equal maps give equal bytes whatever their hashing.
impl<K, V> Codec for std::collections::HashMap<K, V>
where
    K: Codec + Ord + Eq + std::hash::Hash + Clone,
    V: Codec + Clone,
{
    fn put(&self, w: &mut Writer) {
        let mut e: Vec<(K, V)> = self.iter().map(|(k, v)| (k.clone(), v.clone())).collect();
        e.sort_by(|a, b| a.0.cmp(&b.0));
        e.put(w);
    }
    fn get(r: &mut Reader<'_>) -> Result<Self> {
        let e: Vec<(K, V)> = Codec::get(r)?;
        Ok(e.into_iter().collect())
    }
}

impl<T> Codec for std::marker::PhantomData<T> {
    fn put(&self, _: &mut Writer) {}
    fn get(_: &mut Reader<'_>) -> Result<Self> {
        Ok(std::marker::PhantomData)
    }
}

macro_rules! tuple_codec {
    ($($n:ident),*) => {
        impl<$($n: Codec),*> Codec for ($($n,)*) {
            #[allow(non_snake_case)]
            fn put(&self, w: &mut Writer) {
                let ($($n,)*) = self;
                $($n.put(w);)*
            }
            fn get(r: &mut Reader<'_>) -> Result<Self> {
                Ok(($($n::get(r)?,)*))
            }
        }
    };
}
tuple_codec!(A, B);
tuple_codec!(A, B, C);
tuple_codec!(A, B, C, E);

impl Codec for nalgebra::Vector2<f64> {
    fn put(&self, w: &mut Writer) {
        self.x.put(w);
        self.y.put(w);
    }
    fn get(r: &mut Reader<'_>) -> Result<Self> {
        Ok(Self::new(f64::get(r)?, f64::get(r)?))
    }
}

impl Codec for nalgebra::Vector3<f64> {
    fn put(&self, w: &mut Writer) {
        self.x.put(w);
        self.y.put(w);
        self.z.put(w);
    }
    fn get(r: &mut Reader<'_>) -> Result<Self> {
        Ok(Self::new(f64::get(r)?, f64::get(r)?, f64::get(r)?))
    }
}

impl Codec for nalgebra::Matrix3<f64> {
    fn put(&self, w: &mut Writer) {
        for x in self.iter() {
            x.put(w);
        }
    }
    fn get(r: &mut Reader<'_>) -> Result<Self> {
        let mut m = Self::zeros();
        for x in m.iter_mut() {
            *x = f64::get(r)?;
        }
        Ok(m)
    }
}

impl Codec for nalgebra::UnitQuaternion<f64> {
    fn put(&self, w: &mut Writer) {
        for x in self.coords.iter() {
            x.put(w);
        }
    }
    fn get(r: &mut Reader<'_>) -> Result<Self> {
        let c = [f64::get(r)?, f64::get(r)?, f64::get(r)?, f64::get(r)?];
        // Stored exactly: no renormalization, so the restored rotation is the same bits.
        Ok(nalgebra::UnitQuaternion::new_unchecked(
            nalgebra::Quaternion::new(c[3], c[0], c[1], c[2]),
        ))
    }
}

/// Implement [`Codec`] for a struct by its fields, in order. Every field must be named: the
/// destructuring makes a forgotten field a compile error.
///
/// `codec_struct!([D: Dim] Pair<D> { i, j, kind });` (the brackets hold the generics, possibly
/// empty).
#[macro_export]
macro_rules! codec_struct {
    ([$($g:tt)*] $t:ty { $($f:ident),* $(,)? }) => {
        impl<$($g)*> $crate::checkpoint::Codec for $t {
            fn put(&self, w: &mut $crate::checkpoint::Writer) {
                let Self { $($f),* } = self;
                $($crate::checkpoint::Codec::put($f, w);)*
            }
            fn get(r: &mut $crate::checkpoint::Reader<'_>) -> $crate::Result<Self> {
                $(let $f = $crate::checkpoint::Codec::get(r)?;)*
                Ok(Self { $($f),* })
            }
        }
    };
}

/// Implement [`Codec`] for an enum: one-byte tag, then the variant's fields. Variants are unit,
/// `V { a, b }` or `V(a, b)` (positional names of your choice).
///
/// `codec_enum!([] PairKind { 0 => Bonded, 1 => Contact, 2 => Open });`
#[macro_export]
macro_rules! codec_enum {
    ([$($g:tt)*] $t:ty { $($tag:literal => $v:ident $({ $($f:ident),* })? $(( $($p:ident),* ))?),* $(,)? }) => {
        impl<$($g)*> $crate::checkpoint::Codec for $t {
            #[allow(non_snake_case, unused_variables)]
            fn put(&self, w: &mut $crate::checkpoint::Writer) {
                match self {
                    $(Self::$v $({ $($f),* })? $(( $($p),* ))? => {
                        $crate::checkpoint::Codec::put(&($tag as u8), w);
                        $($($crate::checkpoint::Codec::put($f, w);)*)?
                        $($($crate::checkpoint::Codec::put($p, w);)*)?
                    })*
                }
            }
            #[allow(non_snake_case)]
            fn get(r: &mut $crate::checkpoint::Reader<'_>) -> $crate::Result<Self> {
                let tag = <u8 as $crate::checkpoint::Codec>::get(r)?;
                match tag {
                    $($tag => Ok(Self::$v
                        $({ $($f: $crate::checkpoint::Codec::get(r)?),* })?
                        $(( $({ let $p = $crate::checkpoint::Codec::get(r)?; $p }),* ))?
                    ),)*
                    other => Err(r.bad(&format!(
                        "unknown {} variant tag {other}",
                        stringify!($t)
                    ))),
                }
            }
        }
    };
}

/// Write `bytes` to `path` atomically: `path.tmp`, flushed to disk, renamed over `path`, the
/// directory flushed. A process killed at any point leaves the old file or the new one.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<()> {
    write_atomic_with(path, bytes, false)
}

fn write_atomic_with(path: &Path, bytes: &[u8], stall: bool) -> Result<()> {
    let io = |e: std::io::Error, p: &Path| McaError::Io {
        path: p.display().to_string(),
        message: e.to_string(),
    };
    let tmp = tmp_path(path);
    {
        let mut f = std::fs::File::create(&tmp).map_err(|e| io(e, &tmp))?;
        if stall {
            // Fault injection for the kill test: half the file, on disk, then wait to be killed.
            f.write_all(&bytes[..bytes.len() / 2])
                .map_err(|e| io(e, &tmp))?;
            f.sync_all().map_err(|e| io(e, &tmp))?;
            loop {
                std::thread::sleep(std::time::Duration::from_secs(1));
            }
        }
        f.write_all(bytes).map_err(|e| io(e, &tmp))?;
        f.sync_all().map_err(|e| io(e, &tmp))?;
    }
    std::fs::rename(&tmp, path).map_err(|e| io(e, path))?;
    if let Some(dir) = path.parent() {
        let dir = if dir.as_os_str().is_empty() {
            Path::new(".")
        } else {
            dir
        };
        if let Ok(d) = std::fs::File::open(dir) {
            // Not every platform can sync a directory; the rename is already done.
            let _ = d.sync_all();
        }
    }
    Ok(())
}

fn tmp_path(path: &Path) -> PathBuf {
    let mut s = path.as_os_str().to_owned();
    s.push(".tmp");
    PathBuf::from(s)
}

/// The environment variable of the fault-injection hook: `MCA_CHECKPOINT_STALL=n` makes the
/// n-th [`CheckpointDir::write`] of this process (counted from 1) stop half-way, with half the temporary
/// file on disk, and wait forever — so a test can kill the process in the middle of a write.
pub const STALL_ENV: &str = "MCA_CHECKPOINT_STALL";

fn stall_here() -> bool {
    use std::sync::atomic::{AtomicU64, Ordering};
    static WRITES: AtomicU64 = AtomicU64::new(0);
    let n = WRITES.fetch_add(1, Ordering::SeqCst) + 1;
    std::env::var(STALL_ENV)
        .ok()
        .and_then(|v| v.parse::<u64>().ok())
        == Some(n)
}

/// Read a whole file, with a message naming it.
pub fn read_file(path: &Path) -> Result<Vec<u8>> {
    std::fs::read(path).map_err(|e| McaError::Io {
        path: path.display().to_string(),
        message: e.to_string(),
    })
}

/// The kind and format version recorded in a checkpoint's header, without checking the rest.
pub fn peek_kind(bytes: &[u8]) -> Option<(u32, String)> {
    let mut r = Reader::payload(bytes, "<peek>");
    if r.take(8).ok()? != MAGIC {
        return None;
    }
    let v = u32::get(&mut r).ok()?;
    let k = String::get(&mut r).ok()?;
    Some((v, k))
}

/// When to write checkpoints: every so many steps and/or every so many wall-clock seconds.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct Schedule {
    /// Every this many steps (`None`: not by steps).
    pub every_steps: Option<u64>,
    /// Every this many seconds of wall-clock time (`None`: not by time).
    pub every_seconds: Option<f64>,
}

/// A run's checkpoint directory: files `ckpt-<step>.mca`, the last `keep` of them kept.
#[derive(Debug)]
pub struct CheckpointDir {
    dir: PathBuf,
    keep: usize,
    schedule: Schedule,
    last_write: std::time::Instant,
}

impl CheckpointDir {
    /// Use (and create) `dir`, keeping the last `keep ≥ 1` checkpoints, written by `schedule`.
    pub fn new(dir: &Path, keep: usize, schedule: Schedule) -> Result<Self> {
        if keep == 0 {
            return Err(McaError::OutOfRange {
                name: "checkpoints kept",
                value: 0.0,
                allowed: "≥ 1",
            });
        }
        if let Some(n) = schedule.every_steps {
            if n == 0 {
                return Err(McaError::OutOfRange {
                    name: "checkpoint interval (steps)",
                    value: 0.0,
                    allowed: "≥ 1",
                });
            }
        }
        if let Some(s) = schedule.every_seconds {
            if !(s.is_finite() && s > 0.0) {
                return Err(McaError::OutOfRange {
                    name: "checkpoint interval (s)",
                    value: s,
                    allowed: "finite and > 0",
                });
            }
        }
        std::fs::create_dir_all(dir).map_err(|e| McaError::Io {
            path: dir.display().to_string(),
            message: e.to_string(),
        })?;
        Ok(CheckpointDir {
            dir: dir.to_path_buf(),
            keep,
            schedule,
            last_write: std::time::Instant::now(),
        })
    }

    /// The directory.
    pub fn dir(&self) -> &Path {
        &self.dir
    }

    /// Whether a checkpoint is due after step `step` (by steps or by time since the last write).
    pub fn due(&self, step: u64) -> bool {
        self.schedule
            .every_steps
            .is_some_and(|n| step > 0 && step % n == 0)
            || self
                .schedule
                .every_seconds
                .is_some_and(|s| self.last_write.elapsed().as_secs_f64() >= s)
    }

    /// Write the checkpoint of step `step` atomically and drop the oldest beyond `keep`.
    pub fn write(&mut self, step: u64, bytes: &[u8]) -> Result<PathBuf> {
        let path = self.dir.join(format!("ckpt-{step:012}.mca"));
        write_atomic_with(&path, bytes, stall_here())?;
        self.last_write = std::time::Instant::now();
        let files = self.files()?;
        if files.len() > self.keep {
            for (_, p) in &files[..files.len() - self.keep] {
                let _ = std::fs::remove_file(p);
            }
        }
        Ok(path)
    }

    /// Checkpoint files, oldest first, with their steps.
    pub fn files(&self) -> Result<Vec<(u64, PathBuf)>> {
        list(&self.dir)
    }

    /// The newest checkpoint of `kind` in `dir` that opens cleanly (header, length and hash),
    /// with the files skipped on the way and why (an interrupted write leaves a `.tmp` file,
    /// which is never considered).
    pub fn latest(dir: &Path, kind: &str) -> Result<Option<Latest>> {
        let mut skipped = Vec::new();
        for (step, path) in list(dir)?.into_iter().rev() {
            let bytes = read_file(&path)?;
            match Reader::open(&bytes, kind, &path.display().to_string()) {
                Ok(_) => {
                    return Ok(Some(Latest {
                        step,
                        path,
                        bytes,
                        skipped,
                    }))
                }
                Err(e) => skipped.push((path, e.to_string())),
            }
        }
        if let Some((_, e)) = skipped.first() {
            return Err(McaError::Checkpoint {
                path: dir.display().to_string(),
                message: format!("no readable checkpoint (the newest: {e})"),
            });
        }
        Ok(None)
    }
}

/// The newest readable checkpoint of a directory.
#[derive(Debug)]
pub struct Latest {
    /// Its step.
    pub step: u64,
    /// Its file.
    pub path: PathBuf,
    /// Its bytes (already checked by [`Reader::open`]).
    pub bytes: Vec<u8>,
    /// Newer files that did not open, with the reason.
    pub skipped: Vec<(PathBuf, String)>,
}

fn list(dir: &Path) -> Result<Vec<(u64, PathBuf)>> {
    let rd = std::fs::read_dir(dir).map_err(|e| McaError::Io {
        path: dir.display().to_string(),
        message: e.to_string(),
    })?;
    let mut v: Vec<(u64, PathBuf)> = rd
        .filter_map(|e| e.ok())
        .filter_map(|e| {
            let name = e.file_name().into_string().ok()?;
            let step = name.strip_prefix("ckpt-")?.strip_suffix(".mca")?;
            Some((step.parse().ok()?, e.path()))
        })
        .collect();
    v.sort();
    Ok(v)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[derive(Debug, PartialEq)]
    struct S {
        a: f64,
        b: Vec<(u32, Option<String>)>,
        c: [bool; 2],
    }
    codec_struct!([] S { a, b, c });

    #[derive(Debug, PartialEq)]
    enum E {
        A,
        B { x: f64 },
        C(u8, f64),
    }
    codec_enum!([] E { 0 => A, 1 => B { x }, 2 => C(p, q) });

    #[test]
    fn round_trip_is_exact() {
        let s = S {
            a: -0.1 + 1e-300,
            b: vec![(7, None), (u32::MAX, Some("σ".into()))],
            c: [true, false],
        };
        let es = vec![E::A, E::B { x: f64::NAN }, E::C(3, f64::MIN_POSITIVE)];
        let mut w = Writer::new();
        s.put(&mut w);
        es.put(&mut w);
        let bytes = w.finish("test");
        let mut r = Reader::open(&bytes, "test", "<mem>").unwrap();
        assert_eq!(S::get(&mut r).unwrap(), s);
        let back = Vec::<E>::get(&mut r).unwrap();
        r.finish().unwrap();
        assert_eq!(back[0], E::A);
        assert!(matches!(back[1], E::B { x } if x.to_bits() == f64::NAN.to_bits()));
        assert_eq!(back[2], E::C(3, f64::MIN_POSITIVE));
    }

    #[test]
    fn damaged_files_are_refused() {
        let mut w = Writer::new();
        vec![1.0f64; 10].put(&mut w);
        let bytes = w.finish("test");
        assert!(Reader::open(&bytes, "test", "f").is_ok());
        // Truncated.
        let e = Reader::open(&bytes[..bytes.len() - 3], "test", "f").unwrap_err();
        assert!(e.to_string().contains("truncated"), "{e}");
        // Flipped bit.
        let mut bad = bytes.clone();
        let k = bad.len() - 20;
        bad[k] ^= 1;
        let e = Reader::open(&bad, "test", "f").unwrap_err();
        assert!(e.to_string().contains("hash"), "{e}");
        // Other kind.
        let e = Reader::open(&bytes, "other", "f").unwrap_err();
        assert!(e.to_string().contains("not a other"), "{e}");
        // Other version.
        let mut old = bytes.clone();
        old[8..12].copy_from_slice(&7u32.to_le_bytes());
        let e = Reader::open(&old, "test", "f").unwrap_err();
        assert!(
            matches!(
                e,
                McaError::CheckpointVersion {
                    found: 7,
                    supported: FORMAT_VERSION,
                    ..
                }
            ),
            "{e}"
        );
        // Not a checkpoint.
        assert!(Reader::open(b"hello", "test", "f").is_err());
        // A huge length in a corrupted payload is refused before allocating.
        let mut w = Writer::new();
        u64::MAX.put(&mut w);
        let b = w.finish("test");
        let mut r = Reader::open(&b, "test", "f").unwrap();
        assert!(Vec::<f64>::get(&mut r).is_err());
    }
}
