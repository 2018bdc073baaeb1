//! LAMMPS files: `dump custom` text files read, `atom_style sphere` data files written,
//! so that specimens pass between granhet and LAMMPS (and the golden tests compare the
//! two codes on the same bits).
//!
//! A dump is read whole; each frame's `NUMBER OF ATOMS` is checked against the lines
//! the file still holds before anything is allocated for it, so a header that claims
//! 2^40 atoms is an error naming its line, not an allocation of terabytes. Every error
//! names the file and, when it comes from a line, the line (1-based) and what is
//! wrong there.

use std::fmt::Write as _;
use std::path::Path;

/// Errors of LAMMPS files.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum LammpsError {
    /// The file cannot be opened, read or written.
    #[error("{path}: {message}")]
    Io {
        /// The file.
        path: String,
        /// The system's message.
        message: String,
    },
    /// A line is not what the dump format has at that place.
    #[error("{path}, line {line}: {message}")]
    Syntax {
        /// The file.
        path: String,
        /// 1-based line.
        line: usize,
        /// What is wrong.
        message: String,
    },
    /// The `ITEM: ATOMS` header lacks a column the reader needs.
    #[error("{path}, line {line}: the ATOMS columns ({columns}) have no {missing}")]
    MissingColumn {
        /// The file.
        path: String,
        /// 1-based line of the `ITEM: ATOMS` header.
        line: usize,
        /// What is missing, e.g. "`id`" or "`radius` or `diameter`".
        missing: String,
        /// The columns the header names.
        columns: String,
    },
    /// A frame declares more atoms than the file has lines left.
    #[error(
        "{path}, line {line}: NUMBER OF ATOMS is {declared} but only {available} lines follow the ATOMS header; the file is truncated or the count is wrong"
    )]
    Truncated {
        /// The file.
        path: String,
        /// 1-based line of the `ITEM: ATOMS` header.
        line: usize,
        /// The declared count.
        declared: u64,
        /// Lines left in the file.
        available: usize,
    },
    /// An atom id appears twice in one frame.
    #[error("{path}, line {line}: atom id {id} appears twice in the frame")]
    DuplicateId {
        /// The file.
        path: String,
        /// 1-based line of the second occurrence.
        line: usize,
        /// The id.
        id: u64,
    },
    /// A value is not a number, or out of its range.
    #[error("{path}, line {line}: column `{column}` = `{value}`: {reason}")]
    BadValue {
        /// The file.
        path: String,
        /// 1-based line.
        line: usize,
        /// Column name.
        column: String,
        /// The text found.
        value: String,
        /// The rule it breaks.
        reason: &'static str,
    },
    /// An input of the data-file writer is invalid; nothing was written.
    #[error("cannot write {path}: {message}")]
    Invalid {
        /// The file that was to be written.
        path: String,
        /// What is wrong, naming the input (and the atom, by index from 0).
        message: String,
    },
}

/// One frame of a dump, atoms sorted by id.
#[derive(Debug, Clone, PartialEq)]
pub struct DumpFrame {
    /// `ITEM: TIMESTEP`.
    pub timestep: u64,
    /// `ITEM: TIME`, s (present with `dump_modify time yes`).
    pub time: Option<f64>,
    /// `ITEM: BOX BOUNDS`: `[lo, hi]` along x, y and z, m.
    pub bounds: [[f64; 2]; 3],
    /// Boundary flags of the header per axis (`pp`, `ff`, `fm`, ...); empty when the
    /// header names none (old dumps).
    pub boundary: Vec<String>,
    /// Atom ids, increasing.
    pub ids: Vec<u64>,
    /// Radii, m (the `radius` column, or half the `diameter` column).
    pub radii: Vec<f64>,
    /// Centres `(x, y)`, m (the `x y` columns, else the unwrapped `xu yu`, else the
    /// scaled `xs ys` times the box).
    pub positions: Vec<[f64; 2]>,
    /// Velocities `(vx, vy)`, m/s, when the dump has them.
    pub velocities: Option<Vec<[f64; 2]>>,
    /// Forces `(fx, fy)`, N, when the dump has them.
    pub forces: Option<Vec<[f64; 2]>>,
    /// Every other column (`z`, `mass`, `omegaz`, computes, ...) by name, in the
    /// header's order, each sorted by id like the rest. Values are read as `f64`
    /// (integers exactly up to 2^53); they may be NaN or infinite.
    pub columns: Vec<(String, Vec<f64>)>,
}

/// Reads every frame of a `dump custom` text file.
///
/// A frame is its header items, `ITEM: TIMESTEP`, `ITEM: NUMBER OF ATOMS`,
/// `ITEM: BOX BOUNDS` (orthogonal boxes; a triclinic header is refused) and optionally
/// `ITEM: TIME` and `ITEM: UNITS`, in any order, then `ITEM: ATOMS` naming the
/// columns, in any order, and one line per atom. Required columns: `id`, `radius` or
/// `diameter`, `x y` (or `xu yu`, or the scaled `xs ys`); optional `vx vy` and
/// `fx fy` (both of a pair or neither); any others are kept in
/// [`DumpFrame::columns`]. Ids must be non-negative integers, unique in a frame; radii
/// positive and finite; positions, velocities and forces finite.
pub fn read_dump(path: &Path) -> Result<Vec<DumpFrame>, LammpsError> {
    let name = path.display().to_string();
    let text = std::fs::read_to_string(path).map_err(|e| LammpsError::Io {
        path: name.clone(),
        message: e.to_string(),
    })?;
    parse_dump(&text, &name)
}

/// [`read_dump`] of text already in memory; `source_name` names it in errors.
pub fn parse_dump(text: &str, source_name: &str) -> Result<Vec<DumpFrame>, LammpsError> {
    let lines: Vec<&str> = text.lines().collect();
    let mut p = Parser {
        lines: &lines,
        at: 0,
        path: source_name,
    };
    let mut frames = Vec::new();
    while p.skip_blank() {
        frames.push(p.frame()?);
    }
    if frames.is_empty() {
        return Err(p.syntax(1, "no frame: the file holds no `ITEM:` header".into()));
    }
    Ok(frames)
}

struct Parser<'a> {
    lines: &'a [&'a str],
    /// Index of the next line to read.
    at: usize,
    path: &'a str,
}

/// The header items of a frame besides its atoms.
struct Head {
    timestep: u64,
    time: Option<f64>,
    bounds: [[f64; 2]; 3],
    boundary: Vec<String>,
}

/// The columns of the centres.
enum Position {
    /// `x y` or `xu yu`, m.
    Plain([usize; 2]),
    /// `xs ys`, fractions of the box.
    Scaled([usize; 2]),
}

/// Where each column the reader needs sits in a row.
struct Layout {
    id: usize,
    /// Column of the radius, and whether it holds the diameter.
    size: (usize, bool),
    pos: Position,
    vel: Option<[usize; 2]>,
    force: Option<[usize; 2]>,
    /// The other columns.
    extra: Vec<usize>,
}

impl<'a> Parser<'a> {
    fn syntax(&self, line: usize, message: String) -> LammpsError {
        LammpsError::Syntax {
            path: self.path.to_string(),
            line,
            message,
        }
    }

    /// Moves past blank lines; whether a line is left.
    fn skip_blank(&mut self) -> bool {
        while self.at < self.lines.len() && self.lines[self.at].trim().is_empty() {
            self.at += 1;
        }
        self.at < self.lines.len()
    }

    /// The next line and its 1-based number; `what` names what was expected there.
    fn next(&mut self, what: &str) -> Result<(&'a str, usize), LammpsError> {
        if self.at >= self.lines.len() {
            return Err(self.syntax(
                self.lines.len() + 1,
                format!("the file ends where {what} was expected"),
            ));
        }
        let line = self.lines[self.at];
        self.at += 1;
        Ok((line.trim(), self.at))
    }

    fn frame(&mut self) -> Result<DumpFrame, LammpsError> {
        let mut timestep = None;
        let mut time = None;
        let mut natoms: Option<u64> = None;
        let mut bounds = None;
        let mut boundary = Vec::new();
        // Items met in this frame (their first two words).
        let mut seen: Vec<String> = Vec::new();
        loop {
            let (line, no) = self.next("an `ITEM:` header")?;
            let Some(item) = line.strip_prefix("ITEM:").map(str::trim) else {
                return Err(self.syntax(
                    no,
                    format!("expected an `ITEM:` header, found `{}`", clip(line)),
                ));
            };
            let key = item
                .split_whitespace()
                .take(2)
                .collect::<Vec<_>>()
                .join(" ");
            if seen.contains(&key) {
                return Err(self.syntax(
                    no,
                    format!("a second `ITEM: {key}` before the frame's `ITEM: ATOMS`"),
                ));
            }
            seen.push(key);
            if item == "TIMESTEP" {
                let (v, n) = self.next("the timestep")?;
                timestep = Some(v.parse::<u64>().map_err(|_| {
                    self.syntax(
                        n,
                        format!("the timestep `{}` is not an integer >= 0", clip(v)),
                    )
                })?);
            } else if item == "TIME" {
                let (v, n) = self.next("the time")?;
                time = Some(finite(v).ok_or_else(|| {
                    self.syntax(n, format!("the time `{}` is not a finite number", clip(v)))
                })?);
            } else if item == "UNITS" {
                self.next("the units")?;
            } else if item == "NUMBER OF ATOMS" {
                let (v, n) = self.next("the number of atoms")?;
                let count = v.parse::<u64>().map_err(|_| {
                    self.syntax(
                        n,
                        format!("the number of atoms `{}` is not an integer >= 0", clip(v)),
                    )
                })?;
                natoms = Some(count);
            } else if let Some(flags) = item_args(item, "BOX BOUNDS") {
                let flags: Vec<&str> = flags.split_whitespace().collect();
                if flags.iter().any(|f| matches!(*f, "xy" | "xz" | "yz")) {
                    return Err(self.syntax(
                        no,
                        "a triclinic box (tilt factors xy xz yz) is not supported; \
                         write the dump from an orthogonal box"
                            .into(),
                    ));
                }
                if !(flags.is_empty() || flags.len() == 3) {
                    return Err(self.syntax(
                        no,
                        format!(
                            "expected three boundary flags (e.g. `pp pp pp`), found `{}`",
                            clip(&flags.join(" "))
                        ),
                    ));
                }
                boundary = flags.iter().map(|f| f.to_string()).collect();
                let mut b = [[0.0; 2]; 3];
                for (axis, row) in ["x", "y", "z"].iter().zip(b.iter_mut()) {
                    let (v, n) = self.next(&format!("the {axis} bounds"))?;
                    let t: Vec<&str> = v.split_whitespace().collect();
                    let lo_hi = if t.len() == 2 {
                        finite(t[0]).zip(finite(t[1]))
                    } else {
                        None
                    };
                    match lo_hi {
                        Some((lo, hi)) if lo <= hi => *row = [lo, hi],
                        _ => {
                            return Err(self.syntax(
                                n,
                                format!(
                                    "expected the {axis} bounds `lo hi`, two finite numbers \
                                     with lo <= hi, found `{}`",
                                    clip(v)
                                ),
                            ));
                        }
                    }
                }
                bounds = Some(b);
            } else if let Some(cols) = item_args(item, "ATOMS") {
                let names: Vec<&str> = cols.split_whitespace().collect();
                let Some(timestep) = timestep else {
                    return Err(self.syntax(no, "`ITEM: ATOMS` before `ITEM: TIMESTEP`".into()));
                };
                let Some(count) = natoms else {
                    return Err(
                        self.syntax(no, "`ITEM: ATOMS` before `ITEM: NUMBER OF ATOMS`".into())
                    );
                };
                let Some(bounds) = bounds else {
                    return Err(self.syntax(no, "`ITEM: ATOMS` before `ITEM: BOX BOUNDS`".into()));
                };
                let head = Head {
                    timestep,
                    time,
                    bounds,
                    boundary,
                };
                return self.atoms(&names, no, count, head);
            } else {
                return Err(self.syntax(
                    no,
                    format!(
                        "unknown item `ITEM: {}` (known: TIMESTEP, TIME, UNITS, NUMBER OF \
                         ATOMS, BOX BOUNDS, ATOMS)",
                        clip(item)
                    ),
                ));
            }
        }
    }

    fn layout(&self, names: &[&str], no: usize) -> Result<Layout, LammpsError> {
        for (k, a) in names.iter().enumerate() {
            if names[..k].contains(a) {
                return Err(self.syntax(no, format!("column `{a}` appears twice")));
            }
        }
        let find = |n: &str| names.iter().position(|c| *c == n);
        let missing = |what: &str| LammpsError::MissingColumn {
            path: self.path.to_string(),
            line: no,
            missing: what.to_string(),
            columns: names.join(" "),
        };
        let pair = |a: &str, b: &str| -> Result<Option<[usize; 2]>, LammpsError> {
            match (find(a), find(b)) {
                (Some(i), Some(j)) => Ok(Some([i, j])),
                (None, None) => Ok(None),
                _ => Err(self.syntax(
                    no,
                    format!("columns `{a}` and `{b}` come together; the header has only one"),
                )),
            }
        };
        let id = find("id").ok_or_else(|| missing("`id`"))?;
        let size = match (find("radius"), find("diameter")) {
            (Some(k), _) => (k, false),
            (None, Some(k)) => (k, true),
            (None, None) => return Err(missing("`radius` or `diameter`")),
        };
        let pos = match (pair("x", "y")?, pair("xu", "yu")?, pair("xs", "ys")?) {
            (Some(p), _, _) | (None, Some(p), _) => Position::Plain(p),
            (None, None, Some(p)) => Position::Scaled(p),
            (None, None, None) => return Err(missing("`x y` (or `xu yu`, `xs ys`)")),
        };
        let pos_cols = match pos {
            Position::Plain(c) | Position::Scaled(c) => c,
        };
        let vel = pair("vx", "vy")?;
        let force = pair("fx", "fy")?;
        let mut used = vec![id, size.0, pos_cols[0], pos_cols[1]];
        used.extend(vel.into_iter().flatten());
        used.extend(force.into_iter().flatten());
        let extra = (0..names.len()).filter(|k| !used.contains(k)).collect();
        Ok(Layout {
            id,
            size,
            pos,
            vel,
            force,
            extra,
        })
    }

    /// The `count` atom lines after the `ITEM: ATOMS` header at line `no`.
    fn atoms(
        &mut self,
        names: &[&str],
        no: usize,
        count: u64,
        head: Head,
    ) -> Result<DumpFrame, LammpsError> {
        let lay = self.layout(names, no)?;
        // Bounded before anything is allocated: each atom takes one of the lines left.
        let available = self.lines.len() - self.at;
        if count > available as u64 {
            return Err(LammpsError::Truncated {
                path: self.path.to_string(),
                line: no,
                declared: count,
                available,
            });
        }
        let n = count as usize;
        let mut ids = Vec::with_capacity(n);
        let mut rows: Vec<Vec<f64>> = vec![Vec::with_capacity(n); names.len()];
        let mut row_line = Vec::with_capacity(n);
        for _ in 0..n {
            let (line, ln) = self.next("an atom line")?;
            let mut k = 0;
            for tok in line.split_whitespace() {
                if k == names.len() {
                    k += 1;
                    break;
                }
                let bad = |reason| LammpsError::BadValue {
                    path: self.path.to_string(),
                    line: ln,
                    column: names[k].to_string(),
                    value: clip(tok),
                    reason,
                };
                if k == lay.id {
                    let id = tok
                        .parse::<u64>()
                        .map_err(|_| bad("an atom id is an integer >= 0"))?;
                    ids.push(id);
                } else {
                    let v = tok.parse::<f64>().map_err(|_| bad("not a number"))?;
                    let needs_finite = k != lay.size.0 && !lay.extra.contains(&k);
                    if k == lay.size.0 && !(v.is_finite() && v > 0.0) {
                        return Err(bad("a radius or diameter is finite and > 0"));
                    }
                    if needs_finite && !v.is_finite() {
                        return Err(bad("positions, velocities and forces are finite"));
                    }
                    rows[k].push(v);
                }
                k += 1;
            }
            if k != names.len() {
                let found = line.split_whitespace().count();
                return Err(self.syntax(
                    ln,
                    format!(
                        "expected {} values (the ATOMS columns), found {found}",
                        names.len()
                    ),
                ));
            }
            row_line.push(ln);
        }
        // Sort by id; a repeated id is an error naming its second line.
        let mut order: Vec<usize> = (0..n).collect();
        order.sort_by_key(|&k| (ids[k], row_line[k]));
        for w in order.windows(2) {
            if ids[w[0]] == ids[w[1]] {
                return Err(LammpsError::DuplicateId {
                    path: self.path.to_string(),
                    line: row_line[w[1]],
                    id: ids[w[1]],
                });
            }
        }
        let col = |k: usize| -> Vec<f64> { order.iter().map(|&r| rows[k][r]).collect() };
        let col2 = |[a, b]: [usize; 2]| -> Vec<[f64; 2]> {
            order.iter().map(|&r| [rows[a][r], rows[b][r]]).collect()
        };
        let (size_col, diameter) = lay.size;
        let radii = order
            .iter()
            .map(|&r| {
                let v = rows[size_col][r];
                if diameter { 0.5 * v } else { v }
            })
            .collect();
        let bounds = head.bounds;
        let pos = match lay.pos {
            Position::Plain(c) => col2(c),
            Position::Scaled([a, b]) => order
                .iter()
                .map(|&r| {
                    let [[x0, x1], [y0, y1], _] = bounds;
                    [x0 + rows[a][r] * (x1 - x0), y0 + rows[b][r] * (y1 - y0)]
                })
                .collect(),
        };
        Ok(DumpFrame {
            timestep: head.timestep,
            time: head.time,
            bounds,
            boundary: head.boundary,
            ids: order.iter().map(|&r| ids[r]).collect(),
            radii,
            positions: pos,
            velocities: lay.vel.map(col2),
            forces: lay.force.map(col2),
            columns: lay
                .extra
                .iter()
                .map(|&k| (names[k].to_string(), col(k)))
                .collect(),
        })
    }
}

/// What follows the item `name` in a header (`ITEM: ATOMS id x y` -> ` id x y`), or
/// `None` when the header is another item.
fn item_args<'s>(item: &'s str, name: &str) -> Option<&'s str> {
    item.strip_prefix(name)
        .filter(|rest| rest.is_empty() || rest.starts_with(char::is_whitespace))
}

/// A finite number, or `None`.
fn finite(s: &str) -> Option<f64> {
    s.parse::<f64>().ok().filter(|v| v.is_finite())
}

/// At most 60 characters of `s`, for messages about a line that may be huge.
fn clip(s: &str) -> String {
    const MAX: usize = 60;
    if s.chars().count() <= MAX {
        s.to_string()
    } else {
        format!("{}...", s.chars().take(MAX).collect::<String>())
    }
}

/// The density column of a data file.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Density<'a> {
    /// The same for every atom, kg/m^3.
    Uniform(f64),
    /// One per atom, kg/m^3.
    PerAtom(&'a [f64]),
}

/// A 2D packing as a LAMMPS data file (`atom_style sphere`, `dimension 2`).
///
/// Atom `k` gets id `k + 1` and type 1; the z bounds are `-0.5 0.5` (LAMMPS's
/// documented choice for 2D) and every z is 0. The density column is written as given:
/// LAMMPS (version 29 Sep 2021, checked with `dump ... mass`) makes a sphere atom's
/// mass `4/3 pi r^3 rho` also in 2D, so a disk of density `rho_d` and thickness `t`
/// (mass `pi r^2 rho_d t`) needs `rho = 3 rho_d t / (4 r)`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DataFile<'a> {
    /// The first line of the file (LAMMPS ignores it); no line breaks.
    pub title: &'a str,
    /// Centres, m; inside `bounds`.
    pub positions: &'a [[f64; 2]],
    /// Radii, m (written as diameters `2 r`, exact).
    pub radii: &'a [f64],
    /// The density column, kg/m^3, > 0.
    pub density: Density<'a>,
    /// `[lo, hi]` along x and y, m, lo < hi.
    pub bounds: [[f64; 2]; 2],
    /// Velocities, m/s: a `Velocities` section when given (or when `spins` are).
    pub velocities: Option<&'a [[f64; 2]]>,
    /// Spins about z, rad/s (the `wz` of the `Velocities` section).
    pub spins: Option<&'a [f64]>,
}

impl DataFile<'_> {
    /// The file's text. Every float is written in Rust's shortest round-trip form, so
    /// LAMMPS reads back the same bits.
    pub fn to_text(&self, path: &str) -> Result<String, LammpsError> {
        self.check(path)?;
        let n = self.positions.len();
        let mut s = String::with_capacity(64 * (n + 8));
        let [[x0, x1], [y0, y1]] = self.bounds;
        // Writing into a String cannot fail.
        let _ = writeln!(s, "{}\n", self.title);
        let _ = writeln!(s, "{n} atoms\n1 atom types\n");
        let _ = writeln!(
            s,
            "{x0:?} {x1:?} xlo xhi\n{y0:?} {y1:?} ylo yhi\n-0.5 0.5 zlo zhi\n"
        );
        let _ = writeln!(s, "Atoms # sphere\n");
        for (k, (p, r)) in self.positions.iter().zip(self.radii).enumerate() {
            let rho = match self.density {
                Density::Uniform(v) => v,
                Density::PerAtom(v) => v[k],
            };
            let _ = writeln!(
                s,
                "{} 1 {:?} {rho:?} {:?} {:?} 0",
                k + 1,
                2.0 * r,
                p[0],
                p[1]
            );
        }
        if self.velocities.is_some() || self.spins.is_some() {
            let _ = writeln!(s, "\nVelocities\n");
            for k in 0..n {
                let v = self.velocities.map_or([0.0, 0.0], |v| v[k]);
                let w = self.spins.map_or(0.0, |w| w[k]);
                let _ = writeln!(s, "{} {:?} {:?} 0 0 0 {w:?}", k + 1, v[0], v[1]);
            }
        }
        Ok(s)
    }

    fn check(&self, path: &str) -> Result<(), LammpsError> {
        let bad = |message: String| LammpsError::Invalid {
            path: path.to_string(),
            message,
        };
        let n = self.positions.len();
        if self.title.contains(['\n', '\r']) {
            return Err(bad("`title` must be one line".into()));
        }
        for (name, len) in [
            ("radii", Some(self.radii.len())),
            ("velocities", self.velocities.map(<[_]>::len)),
            ("spins", self.spins.map(<[_]>::len)),
            (
                "density",
                match self.density {
                    Density::PerAtom(v) => Some(v.len()),
                    Density::Uniform(_) => None,
                },
            ),
        ] {
            if let Some(len) = len
                && len != n
            {
                return Err(bad(format!("`{name}` has {len} entries for {n} positions")));
            }
        }
        for (axis, [lo, hi]) in ["x", "y"].iter().zip(self.bounds) {
            if !(lo.is_finite() && hi.is_finite() && lo < hi) {
                return Err(bad(format!(
                    "the {axis} bounds [{lo}, {hi}] must be finite with lo < hi"
                )));
            }
        }
        let positive = |v: f64| v.is_finite() && v > 0.0;
        if let Density::Uniform(v) = self.density
            && !positive(v)
        {
            return Err(bad(format!("`density` = {v} must be finite and > 0")));
        }
        for k in 0..n {
            let p = self.positions[k];
            for (axis, (x, [lo, hi])) in ["x", "y"].iter().zip(p.into_iter().zip(self.bounds)) {
                if !(x >= lo && x <= hi) {
                    return Err(bad(format!(
                        "atom {k}: {axis} = {x} is not inside the box [{lo}, {hi}]"
                    )));
                }
            }
            if !positive(self.radii[k]) {
                return Err(bad(format!(
                    "atom {k}: radius {} must be finite and > 0",
                    self.radii[k]
                )));
            }
            if let Density::PerAtom(d) = self.density
                && !positive(d[k])
            {
                return Err(bad(format!(
                    "atom {k}: density {} must be finite and > 0",
                    d[k]
                )));
            }
            if let Some(v) = self.velocities
                && !(v[k][0].is_finite() && v[k][1].is_finite())
            {
                return Err(bad(format!("atom {k}: velocity {:?} must be finite", v[k])));
            }
            if let Some(w) = self.spins
                && !w[k].is_finite()
            {
                return Err(bad(format!("atom {k}: spin {} must be finite", w[k])));
            }
        }
        Ok(())
    }

    /// Writes the file (checked first: nothing is written for an invalid input).
    pub fn write(&self, path: &Path) -> Result<(), LammpsError> {
        let name = path.display().to_string();
        let text = self.to_text(&name)?;
        std::fs::write(path, text).map_err(|e| LammpsError::Io {
            path: name,
            message: e.to_string(),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const DUMP: &str = "\
ITEM: TIMESTEP
500
ITEM: NUMBER OF ATOMS
3
ITEM: BOX BOUNDS pp pp pp
0.0 0.1
-0.05 0.05
-0.5 0.5
ITEM: ATOMS x vy id diameter y vx mass
0.03 2.5 3 0.01 0.01 -1 0.2
0.01 0 1 0.012 0.02 0.5 0.3
0.02 -0.5 2 0.008 0.03 1e-3 0.1
";

    #[test]
    fn reads_any_column_order_sorted_by_id() {
        let f = parse_dump(DUMP, "t").unwrap();
        assert_eq!(f.len(), 1);
        let f = &f[0];
        assert_eq!(f.timestep, 500);
        assert_eq!(f.bounds, [[0.0, 0.1], [-0.05, 0.05], [-0.5, 0.5]]);
        assert_eq!(f.boundary, ["pp", "pp", "pp"]);
        assert_eq!(f.ids, [1, 2, 3]);
        assert_eq!(f.radii, [0.006, 0.004, 0.005]);
        assert_eq!(f.positions, [[0.01, 0.02], [0.02, 0.03], [0.03, 0.01]]);
        assert_eq!(
            f.velocities.as_deref(),
            Some(&[[0.5, 0.0], [1e-3, -0.5], [-1.0, 2.5]][..])
        );
        assert_eq!(f.forces, None);
        assert_eq!(f.columns, [("mass".to_string(), vec![0.3, 0.1, 0.2])]);
    }

    #[test]
    fn reads_several_frames_and_optional_items() {
        // LAMMPS writes UNITS (once) and TIME before TIMESTEP.
        let two = format!(
            "{DUMP}ITEM: UNITS\nsi\nITEM: TIME\n5.01e-4\nITEM: TIMESTEP\n501\n\
             ITEM: NUMBER OF ATOMS\n2\nITEM: BOX BOUNDS\n0 1\n0 2\n0 1\n\
             ITEM: ATOMS id radius xu yu fx fy\n7 0.1 0.5 0.5 1 2\n\
             6 0.1 0.25 0.75 0 0\n\n"
        );
        let f = parse_dump(&two, "t").unwrap();
        assert_eq!(f.len(), 2);
        assert_eq!(f[0].time, None);
        assert_eq!(f[1].timestep, 501);
        assert_eq!(f[1].time, Some(5.01e-4));
        assert!(f[1].boundary.is_empty());
        assert_eq!(f[1].ids, [6, 7]);
        assert_eq!(f[1].positions, [[0.25, 0.75], [0.5, 0.5]]);
        assert_eq!(f[1].forces.as_deref(), Some(&[[0.0, 0.0], [1.0, 2.0]][..]));
        assert_eq!(f[1].velocities, None);
        // Scaled coordinates are fractions of the box.
        let scaled = two.replace("xu yu", "xs ys");
        let f = parse_dump(&scaled, "t").unwrap();
        assert_eq!(f[1].positions, [[0.25, 1.5], [0.5, 1.0]]);
    }

    fn err(text: &str) -> String {
        parse_dump(text, "d.dump").unwrap_err().to_string()
    }

    #[test]
    fn errors_name_the_line_and_the_fault() {
        let e = err(&DUMP.replace("0.02 -0.5 2", "0.02 -0.5 1"));
        assert_eq!(e, "d.dump, line 12: atom id 1 appears twice in the frame");
        let e = err(&DUMP.replace(
            "ITEM: NUMBER OF ATOMS\n3",
            "ITEM: NUMBER OF ATOMS\n1099511627776",
        ));
        assert!(
            e.starts_with("d.dump, line 9: NUMBER OF ATOMS is 1099511627776 but only 3"),
            "{e}"
        );
        let e = err(&DUMP.replace("0.03 2.5 3 0.01", "0.03 2.5 3 -0.01"));
        assert!(
            e.starts_with("d.dump, line 10: column `diameter` = `-0.01`"),
            "{e}"
        );
        let e = err(&DUMP.replace("0.01 0 1 0.012", "0.01 0 1.5 0.012"));
        assert!(e.contains("line 11: column `id` = `1.5`"), "{e}");
        let e = err(&DUMP.replace("0.01 0 1 0.012 0.02 0.5 0.3", "0.01 0 1 0.012 0.02 0.5"));
        assert!(
            e.contains("line 11: expected 7 values (the ATOMS columns), found 6"),
            "{e}"
        );
        let e = err(&DUMP.replace("0.01 0 1 0.012 0.02 0.5 0.3", "0.01 0 1 0.012 nan 0.5 0.3"));
        assert!(e.contains("line 11: column `y` = `nan`"), "{e}");
        let e = err(&DUMP.replace(" diameter", " type"));
        assert!(
            e.contains("line 9: the ATOMS columns (x vy id type y vx mass) have no `radius`"),
            "{e}"
        );
        let e = err(&DUMP.replace(" vy", " q"));
        assert!(
            e.contains("line 9: columns `vx` and `vy` come together"),
            "{e}"
        );
        let e = err(&DUMP.replace("pp pp pp", "xy xz yz pp pp pp"));
        assert!(e.contains("line 5: a triclinic box"), "{e}");
        let e = err(&DUMP.replace("-0.05 0.05", "0.05 -0.05"));
        assert!(e.contains("line 7: expected the y bounds"), "{e}");
        let e = err(&DUMP.replace("ITEM: TIMESTEP\n500", "ITEM: TIMESTEP\n-1"));
        assert!(e.contains("line 2: the timestep `-1`"), "{e}");
        let e = err(&DUMP.replace("ITEM: TIMESTEP\n500\n", ""));
        assert!(
            e.contains("line 7: `ITEM: ATOMS` before `ITEM: TIMESTEP`"),
            "{e}"
        );
        let e = err(&DUMP.replace("ITEM: NUMBER OF ATOMS\n3\n", "ITEM: TIMESTEP\n1\n"));
        assert!(
            e.contains("line 3: a second `ITEM: TIMESTEP` before"),
            "{e}"
        );
        let e = err("");
        assert!(e.contains("no frame"), "{e}");
        let e = err(&DUMP[..DUMP.find("ITEM: ATOMS").unwrap()]);
        assert!(
            e.contains("line 9: the file ends where an `ITEM:` header was expected"),
            "{e}"
        );
        let e = err(&DUMP.replace("ITEM: BOX BOUNDS", "ITEM: BOX"));
        assert!(
            e.contains("line 5: unknown item `ITEM: BOX pp pp pp`"),
            "{e}"
        );
    }

    #[test]
    fn data_file_numbers_parse_back_to_their_bits() {
        let positions = [[0.1 / 3.0, 2.0 / 7.0], [1e-7, 0.5]];
        let radii = [0.005, 1.0 / 300.0];
        let v = [[0.1, -0.2], [1.0 / 3.0, 0.0]];
        let w = [3.0, -1.0 / 7.0];
        let d = DataFile {
            title: "test",
            positions: &positions,
            radii: &radii,
            density: Density::PerAtom(&[2650.0, 1.0 / 3.0]),
            bounds: [[0.0, 1.0], [0.0, 1.0]],
            velocities: Some(&v),
            spins: Some(&w),
        };
        let text = d.to_text("t").unwrap();
        // Every number parses back to its bits.
        let atoms: Vec<Vec<f64>> = text
            .lines()
            .skip_while(|l| !l.starts_with("Atoms"))
            .skip(2)
            .take(2)
            .map(|l| l.split_whitespace().map(|t| t.parse().unwrap()).collect())
            .collect();
        assert_eq!(
            atoms[0],
            [1.0, 1.0, 0.01, 2650.0, 0.1 / 3.0, 2.0 / 7.0, 0.0]
        );
        assert_eq!(atoms[1], [2.0, 1.0, 2.0 / 300.0, 1.0 / 3.0, 1e-7, 0.5, 0.0]);
        let vel: Vec<&str> = text.lines().skip_while(|l| *l != "Velocities").collect();
        assert_eq!(vel[2], format!("1 0.1 -0.2 0 0 0 3.0"));
        assert_eq!(
            vel[3],
            format!("2 {:?} 0.0 0 0 0 {:?}", 1.0 / 3.0, -1.0 / 7.0)
        );
        assert!(text.contains(
            "\n2 atoms\n1 atom types\n\n0.0 1.0 xlo xhi\n0.0 1.0 ylo yhi\n-0.5 0.5 zlo zhi\n"
        ));
    }

    #[test]
    fn data_file_inputs_are_checked() {
        let positions = [[0.5, 0.5], [0.2, 1.5]];
        let d = DataFile {
            title: "t",
            positions: &positions,
            radii: &[0.1, 0.1],
            density: Density::Uniform(1.0),
            bounds: [[0.0, 1.0], [0.0, 1.0]],
            velocities: None,
            spins: None,
        };
        let e = d.to_text("f").unwrap_err().to_string();
        assert_eq!(
            e,
            "cannot write f: atom 1: y = 1.5 is not inside the box [0, 1]"
        );
        let ok = [[0.5, 0.5], [0.2, 0.5]];
        let e = DataFile {
            positions: &ok,
            radii: &[0.1, 0.0],
            ..d
        }
        .to_text("f")
        .unwrap_err();
        assert!(
            e.to_string()
                .contains("atom 1: radius 0 must be finite and > 0")
        );
        let e = DataFile {
            positions: &ok,
            radii: &[0.1],
            ..d
        }
        .to_text("f")
        .unwrap_err();
        assert!(
            e.to_string()
                .contains("`radii` has 1 entries for 2 positions")
        );
        let e = DataFile {
            positions: &ok,
            density: Density::Uniform(f64::NAN),
            ..d
        }
        .to_text("f")
        .unwrap_err();
        assert!(e.to_string().contains("`density` = NaN"));
        let e = DataFile {
            positions: &ok,
            title: "a\nb",
            ..d
        }
        .to_text("f")
        .unwrap_err();
        assert!(e.to_string().contains("`title` must be one line"));
        let e = DataFile {
            positions: &ok,
            bounds: [[0.0, 1.0], [1.0, 1.0]],
            ..d
        }
        .to_text("f")
        .unwrap_err();
        assert!(e.to_string().contains("the y bounds [1, 1]"));
        let v = [[0.0, f64::INFINITY], [0.0, 0.0]];
        let e = DataFile {
            positions: &ok,
            velocities: Some(&v),
            ..d
        }
        .to_text("f")
        .unwrap_err();
        assert!(
            e.to_string()
                .contains("atom 0: velocity [0.0, inf] must be finite")
        );
        let text = DataFile {
            positions: &ok,
            spins: Some(&[1.0, 2.0]),
            ..d
        }
        .to_text("f")
        .unwrap();
        assert!(text.contains("Velocities\n\n1 0.0 0.0 0 0 0 1.0\n2 0.0 0.0 0 0 0 2.0\n"));
    }
}
