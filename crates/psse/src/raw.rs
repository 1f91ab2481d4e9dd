//! PSS/E power-flow RAW files, versions 32, 33 and 34, read into typed records.
//!
//! Blocks in file order, each ended by a record `0` (and the file by `Q`, which may come early:
//! the blocks after it are empty). Version 34 adds the system switching device block after the
//! branches, a branch name and twelve ratings, a generator's `NREG` and `BASLOD`, and may open
//! with system-wide data (`GENERAL, …` records up to `0 / END OF SYSTEM-WIDE DATA`), which is
//! skipped. Areas, zones, owners, inter-area transfers, multi-section line groupings,
//! impedance correction tables and (v34) substations are read and ignored; DC lines, FACTS
//! devices, GNE devices, induction machines and (v34) switching devices are refused, naming
//! the first record, when their block is not empty.

use crate::PsseError;
use crate::record::{Record, Token, split};

/// A RAW file's contents.
#[derive(Debug, Clone, PartialEq)]
pub struct Raw {
    /// The file name it was read from (for messages and provenance).
    pub file: String,
    /// Format version (`REV`): 32, 33 or 34.
    pub version: u32,
    /// System base power `SBASE`, MVA.
    pub s_base_mva: f64,
    /// Base frequency `BASFRQ`, Hz (60 when left out).
    pub f_hz: f64,
    /// The two title lines.
    pub title: [String; 2],
    /// Buses in file order.
    pub buses: Vec<Bus>,
    /// Loads.
    pub loads: Vec<Load>,
    /// Fixed shunts.
    pub fixed_shunts: Vec<FixedShunt>,
    /// Generators (power-flow data).
    pub generators: Vec<Generator>,
    /// Non-transformer branches.
    pub branches: Vec<Branch>,
    /// Two-winding transformers.
    pub transformers: Vec<Transformer>,
    /// Switched shunts.
    pub switched_shunts: Vec<SwitchedShunt>,
}

/// A bus record.
#[derive(Debug, Clone, PartialEq)]
pub struct Bus {
    /// 1-based line in the file.
    pub line: usize,
    /// Bus number `I`.
    pub number: u32,
    /// `NAME`, trimmed.
    pub name: String,
    /// `BASKV`, kV.
    pub base_kv: f64,
    /// `IDE`: 1 load, 2 generator, 3 swing, 4 isolated.
    pub ide: i64,
    /// `VM`, pu.
    pub vm_pu: f64,
    /// `VA`, degrees.
    pub va_deg: f64,
}

/// A load record: constant power, current and admittance parts.
#[derive(Debug, Clone, PartialEq)]
pub struct Load {
    /// 1-based line.
    pub line: usize,
    /// Bus `I`.
    pub bus: u32,
    /// `ID`.
    pub id: String,
    /// `STATUS` in service.
    pub in_service: bool,
    /// `PL`, `QL`: constant power, MW and Mvar.
    pub pl_mw: f64,
    /// See `pl_mw`.
    pub ql_mvar: f64,
    /// `IP`, `IQ`: constant current, MW and Mvar at 1 pu voltage.
    pub ip_mw: f64,
    /// See `ip_mw`.
    pub iq_mvar: f64,
    /// `YP`, `YQ`: constant admittance, MW and Mvar at 1 pu voltage (`YQ` negative for an
    /// inductive load).
    pub yp_mw: f64,
    /// See `yp_mw`.
    pub yq_mvar: f64,
}

/// A fixed shunt record.
#[derive(Debug, Clone, PartialEq)]
pub struct FixedShunt {
    /// 1-based line.
    pub line: usize,
    /// Bus `I`.
    pub bus: u32,
    /// `ID`.
    pub id: String,
    /// `STATUS`.
    pub in_service: bool,
    /// `GL`, MW at 1 pu voltage.
    pub gl_mw: f64,
    /// `BL`, Mvar at 1 pu voltage (positive capacitive).
    pub bl_mvar: f64,
}

/// A generator record (power-flow data).
#[derive(Debug, Clone, PartialEq)]
pub struct Generator {
    /// 1-based line.
    pub line: usize,
    /// Bus `I`.
    pub bus: u32,
    /// `ID`.
    pub id: String,
    /// `PG`, MW.
    pub pg_mw: f64,
    /// `QG`, Mvar.
    pub qg_mvar: f64,
    /// `VS`, pu: the regulated voltage.
    pub vs_pu: f64,
    /// `IREG`: the regulated bus (0: its own).
    pub ireg: u32,
    /// `MBASE`, MVA: the machine base of its dynamic data.
    pub m_base_mva: f64,
    /// `ZR`, `ZX`: source impedance, pu on `MBASE`.
    pub zr_pu: f64,
    /// See `zr_pu`.
    pub zx_pu: f64,
    /// `RT`, `XT`: step-up transformer in the generator record, pu on `MBASE`.
    pub rt_pu: f64,
    /// See `rt_pu`.
    pub xt_pu: f64,
    /// `GTAP`, pu.
    pub gtap_pu: f64,
    /// `STAT`.
    pub in_service: bool,
}

/// A non-transformer branch record.
#[derive(Debug, Clone, PartialEq)]
pub struct Branch {
    /// 1-based line.
    pub line: usize,
    /// `I`, `J`.
    pub from: u32,
    /// See `from`.
    pub to: u32,
    /// `CKT`.
    pub ckt: String,
    /// `R`, `X`, `B`: pu on the system base and the buses' base voltage.
    pub r_pu: f64,
    /// See `r_pu`.
    pub x_pu: f64,
    /// See `r_pu`.
    pub b_pu: f64,
    /// `GI`, `BI`, `GJ`, `BJ`: line-end shunts, pu.
    pub end_shunts_pu: [f64; 4],
    /// `ST`.
    pub in_service: bool,
}

/// A two-winding transformer record (four lines).
#[derive(Debug, Clone, PartialEq)]
pub struct Transformer {
    /// 1-based first line.
    pub line: usize,
    /// `I`, `J`: winding 1 and winding 2 buses.
    pub from: u32,
    /// See `from`.
    pub to: u32,
    /// `CKT`.
    pub ckt: String,
    /// `NAME`.
    pub name: String,
    /// `CW`: 1 ratio in pu of bus base voltage, 2 winding voltage in kV, 3 pu of `NOMV`.
    pub cw: i64,
    /// `CZ`: 1 impedance on the system base, 2 on the winding base, 3 load loss (W) and |Z|.
    pub cz: i64,
    /// `CM`: 1 `MAG1`, `MAG2` as G, B pu on the system base; 2 no-load loss (W) and
    /// excitation current (pu on `SBASE1-2` at `NOMV1`).
    pub cm: i64,
    /// `MAG1`, `MAG2`.
    pub mag: [f64; 2],
    /// `STAT` (1 in service; 0 out; 2–4 a winding open, refused by the import).
    pub stat: i64,
    /// `R1-2`, `X1-2`, `SBASE1-2` (MVA).
    pub r12: f64,
    /// See `r12`.
    pub x12: f64,
    /// See `r12`.
    pub s_base12_mva: f64,
    /// `WINDV1`, `NOMV1` (kV, 0: the bus base), `ANG1` (degrees).
    pub windv1: f64,
    /// See `windv1`.
    pub nomv1_kv: f64,
    /// See `windv1`.
    pub ang1_deg: f64,
    /// `WINDV2`, `NOMV2` (kV).
    pub windv2: f64,
    /// See `windv2`.
    pub nomv2_kv: f64,
}

/// A switched shunt record, kept at its initial admittance `BINIT`.
#[derive(Debug, Clone, PartialEq)]
pub struct SwitchedShunt {
    /// 1-based line.
    pub line: usize,
    /// Bus `I`.
    pub bus: u32,
    /// `STAT`.
    pub in_service: bool,
    /// `BINIT`, Mvar at 1 pu voltage (positive capacitive).
    pub binit_mvar: f64,
}

/// The blocks of a RAW file in order.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Block {
    Bus,
    Load,
    FixedShunt,
    Generator,
    Branch,
    SwitchingDevice,
    Transformer,
    /// Read and ignored (areas, zones, owners, …).
    Ignored(&'static str),
    /// Refused when not empty.
    Refused(&'static str),
    SwitchedShunt,
    /// Everything from here to `Q` is ignored (v34 substations, nested blocks).
    RestIgnored(&'static str),
}

fn blocks(version: u32) -> Vec<Block> {
    use Block::*;
    let mut b = vec![Bus, Load, FixedShunt, Generator, Branch];
    if version >= 34 {
        b.push(SwitchingDevice);
    }
    b.extend([
        Transformer,
        Ignored("area"),
        Refused("two-terminal DC line"),
        Refused("VSC DC line"),
        Ignored("impedance correction table"),
        Refused("multi-terminal DC line"),
        Ignored("multi-section line grouping"),
        Ignored("zone"),
        Ignored("inter-area transfer"),
        Ignored("owner"),
        Refused("FACTS device"),
        SwitchedShunt,
        Refused("GNE device"),
        Refused("induction machine"),
    ]);
    if version >= 34 {
        b.push(RestIgnored("substation"));
    }
    b
}

/// A line of the file with its number and fields.
struct Line<'t> {
    number: usize,
    fields: Vec<Token>,
    text: &'t str,
}

impl Line<'_> {
    fn first(&self) -> &str {
        self.fields.first().map_or("", |t| t.text.as_str())
    }
    fn ends_block(&self) -> bool {
        self.fields
            .first()
            .is_some_and(|t| !t.quoted && t.text == "0")
    }
    fn ends_file(&self) -> bool {
        self.first().eq_ignore_ascii_case("Q") && self.fields.len() == 1
    }
}

/// Reads a RAW file's text; `file` names it in messages.
pub fn parse(text: &str, file: &str) -> Result<Raw, PsseError> {
    let mut lines = Vec::new();
    for (k, t) in text.lines().enumerate() {
        // Version 34 writes field-name comment lines starting with `@!`.
        if t.trim_start().starts_with("@!") {
            continue;
        }
        lines.push((k + 1, t));
    }
    let Some(&(n0, first)) = lines.first() else {
        return Err(PsseError::File {
            file: file.to_owned(),
            message: "empty RAW file".to_owned(),
        });
    };
    let header = record(file, n0, first, "case identification")?;
    let version = header.int(2, "REV", Some(33))?;
    if !(32..=34).contains(&version) {
        return Err(header.err(format!(
            "version (REV) {version} is not supported; this reader takes 32, 33 and 34"
        )));
    }
    let version = version as u32;
    let mut raw = Raw {
        file: file.to_owned(),
        version,
        s_base_mva: header.real(1, "SBASE", Some(100.0))?,
        f_hz: header.real(5, "BASFRQ", Some(60.0))?,
        title: [
            lines.get(1).map_or("", |l| l.1).trim().to_owned(),
            lines.get(2).map_or("", |l| l.1).trim().to_owned(),
        ],
        buses: Vec::new(),
        loads: Vec::new(),
        fixed_shunts: Vec::new(),
        generators: Vec::new(),
        branches: Vec::new(),
        transformers: Vec::new(),
        switched_shunts: Vec::new(),
    };
    if raw.s_base_mva <= 0.0 {
        return Err(header.err(format!("SBASE {} must be positive", raw.s_base_mva)));
    }
    let mut data = Vec::new();
    for &(n, t) in lines.iter().skip(3) {
        let (fields, _) = split(t).map_err(|why| PsseError::at(file, n, why))?;
        if !fields.is_empty() {
            data.push(Line {
                number: n,
                fields,
                text: t,
            });
        }
    }
    let mut at = 0;
    // v34 may open with system-wide data: records whose first field is a word.
    if version >= 34
        && data
            .first()
            .is_some_and(|l| crate::record::parse_real(l.first()).is_none() && !l.ends_file())
    {
        while at < data.len() && !data[at].ends_block() {
            at += 1;
        }
        at += 1;
    }
    for block in blocks(version) {
        if at >= data.len() || data[at].ends_file() {
            return Ok(raw);
        }
        at = read_block(&mut raw, block, &data, at)?;
    }
    match data.get(at) {
        None => Ok(raw),
        Some(l) if l.ends_file() => Ok(raw),
        Some(l) => Err(PsseError::at(
            file,
            l.number,
            format!("unknown record after the last block: '{}'", l.text.trim()),
        )),
    }
}

fn record<'f>(
    file: &'f str,
    n: usize,
    t: &str,
    kind: &'static str,
) -> Result<Record<'f>, PsseError> {
    let (fields, _) = split(t).map_err(|why| PsseError::at(file, n, why))?;
    Ok(Record {
        file,
        line: n,
        kind,
        fields,
    })
}

fn rec<'f>(file: &'f str, l: &Line<'_>, kind: &'static str) -> Record<'f> {
    Record {
        file,
        line: l.number,
        kind,
        fields: l.fields.clone(),
    }
}

/// Reads one block from `data[at]` to its `0` record; returns the index after it.
fn read_block(
    raw: &mut Raw,
    block: Block,
    data: &[Line<'_>],
    mut at: usize,
) -> Result<usize, PsseError> {
    let file = raw.file.clone();
    let file = file.as_str();
    if let Block::RestIgnored(_) = block {
        while at < data.len() && !data[at].ends_file() {
            at += 1;
        }
        return Ok(at);
    }
    while at < data.len() && !data[at].ends_block() {
        let l = &data[at];
        if l.ends_file() {
            return Err(PsseError::at(
                file,
                l.number,
                "'Q' (end of file) inside a block: a block's '0' record is missing",
            ));
        }
        let v = raw.version;
        match block {
            Block::Bus => raw.buses.push(bus(&rec(file, l, "bus"), v)?),
            Block::Load => raw.loads.push(load(&rec(file, l, "load"), v)?),
            Block::FixedShunt => raw
                .fixed_shunts
                .push(fixed_shunt(&rec(file, l, "fixed shunt"), v)?),
            Block::Generator => raw
                .generators
                .push(generator(&rec(file, l, "generator"), v)?),
            Block::Branch => raw.branches.push(branch(&rec(file, l, "branch"), v)?),
            Block::SwitchingDevice | Block::Refused(_) => {
                let what = match block {
                    Block::Refused(w) => w,
                    _ => "system switching device",
                };
                return Err(PsseError::at(
                    file,
                    l.number,
                    format!(
                        "{what} record '{}': {what} data is not supported by the import",
                        l.text.trim()
                    ),
                ));
            }
            Block::Transformer => {
                let (t, used) = transformer(file, data, at, v)?;
                raw.transformers.push(t);
                at += used;
                continue;
            }
            Block::SwitchedShunt => raw
                .switched_shunts
                .push(switched_shunt(&rec(file, l, "switched shunt"), v)?),
            Block::Ignored(_) | Block::RestIgnored(_) => {}
        }
        at += 1;
    }
    Ok(at + 1)
}

fn status(r: &Record<'_>, index: usize, name: &str) -> Result<bool, PsseError> {
    Ok(r.int(index, name, Some(1))? != 0)
}

fn bus(r: &Record<'_>, version: u32) -> Result<Bus, PsseError> {
    r.at_most(13, version)?;
    Ok(Bus {
        line: r.line,
        number: r.bus(0, "I")?,
        name: r.text(1, ""),
        base_kv: r.real(2, "BASKV", Some(0.0))?,
        ide: r.int(3, "IDE", Some(1))?,
        vm_pu: r.real(7, "VM", Some(1.0))?,
        va_deg: r.real(8, "VA", Some(0.0))?,
    })
}

fn load(r: &Record<'_>, version: u32) -> Result<Load, PsseError> {
    r.at_most(if version >= 34 { 17 } else { 14 }, version)?;
    Ok(Load {
        line: r.line,
        bus: r.bus(0, "I")?,
        id: r.text(1, "1"),
        in_service: status(r, 2, "STATUS")?,
        pl_mw: r.real(5, "PL", Some(0.0))?,
        ql_mvar: r.real(6, "QL", Some(0.0))?,
        ip_mw: r.real(7, "IP", Some(0.0))?,
        iq_mvar: r.real(8, "IQ", Some(0.0))?,
        yp_mw: r.real(9, "YP", Some(0.0))?,
        yq_mvar: r.real(10, "YQ", Some(0.0))?,
    })
}

fn fixed_shunt(r: &Record<'_>, version: u32) -> Result<FixedShunt, PsseError> {
    r.at_most(5, version)?;
    Ok(FixedShunt {
        line: r.line,
        bus: r.bus(0, "I")?,
        id: r.text(1, "1"),
        in_service: status(r, 2, "STATUS")?,
        gl_mw: r.real(3, "GL", Some(0.0))?,
        bl_mvar: r.real(4, "BL", Some(0.0))?,
    })
}

fn generator(r: &Record<'_>, version: u32) -> Result<Generator, PsseError> {
    // v34 inserts NREG after IREG (and BASLOD after PB): every field from MBASE on moves by one.
    let s = usize::from(version >= 34);
    r.at_most(if version >= 34 { 30 } else { 28 }, version)?;
    let ireg = r.int(7, "IREG", Some(0))?;
    Ok(Generator {
        line: r.line,
        bus: r.bus(0, "I")?,
        id: r.text(1, "1"),
        pg_mw: r.real(2, "PG", Some(0.0))?,
        qg_mvar: r.real(3, "QG", Some(0.0))?,
        vs_pu: r.real(6, "VS", Some(1.0))?,
        ireg: u32::try_from(ireg)
            .map_err(|_| r.err(format!("field 8 (IREG) {ireg} is not a bus number")))?,
        m_base_mva: r.real(8 + s, "MBASE", Some(100.0))?,
        zr_pu: r.real(9 + s, "ZR", Some(0.0))?,
        zx_pu: r.real(10 + s, "ZX", Some(1.0))?,
        rt_pu: r.real(11 + s, "RT", Some(0.0))?,
        xt_pu: r.real(12 + s, "XT", Some(0.0))?,
        gtap_pu: r.real(13 + s, "GTAP", Some(1.0))?,
        in_service: status(r, 14 + s, "STAT")?,
    })
}

fn branch(r: &Record<'_>, version: u32) -> Result<Branch, PsseError> {
    // v34: a NAME and RATE1..RATE12 replace RATEA..RATEC, so GI moves from field 10 to 20.
    let (gi, count) = if version >= 34 { (19, 34) } else { (9, 24) };
    r.at_most(count, version)?;
    let mut end_shunts_pu = [0.0; 4];
    for (k, (v, name)) in end_shunts_pu
        .iter_mut()
        .zip(["GI", "BI", "GJ", "BJ"])
        .enumerate()
    {
        *v = r.real(gi + k, name, Some(0.0))?;
    }
    Ok(Branch {
        line: r.line,
        from: r.bus(0, "I")?,
        to: r.bus(1, "J")?,
        ckt: r.text(2, "1"),
        r_pu: r.real(3, "R", Some(0.0))?,
        x_pu: r.real(4, "X", None)?,
        b_pu: r.real(5, "B", Some(0.0))?,
        end_shunts_pu,
        in_service: status(r, gi + 4, "ST")?,
    })
}

/// A transformer record from `data[at]`: four lines (five for three windings, refused).
fn transformer(
    file: &str,
    data: &[Line<'_>],
    at: usize,
    version: u32,
) -> Result<(Transformer, usize), PsseError> {
    let r1 = rec(file, &data[at], "transformer");
    r1.at_most(if version >= 34 { 23 } else { 22 }, version)?;
    let (i, j, k) = (r1.bus(0, "I")?, r1.bus(1, "J")?, r1.int(2, "K", Some(0))?);
    let ckt = r1.text(3, "1");
    if k != 0 {
        return Err(r1.err(format!(
            "three-winding transformer {i}-{j}-{k} circuit '{ckt}': three-winding transformers \
             are not supported by the import (no star equivalent yet)"
        )));
    }
    let line = |off: usize, what: &'static str| -> Result<Record<'_>, PsseError> {
        match data.get(at + off) {
            Some(l) if !l.ends_block() && !l.ends_file() => Ok(rec(file, l, what)),
            _ => Err(r1.err(format!(
                "transformer {i}-{j} circuit '{ckt}' is cut short: {what} is missing (a \
                 two-winding transformer takes four lines)"
            ))),
        }
    };
    let r2 = line(1, "transformer impedance line")?;
    let r3 = line(2, "transformer winding 1 line")?;
    let r4 = line(3, "transformer winding 2 line")?;
    r2.at_most(3, version)?;
    r4.at_most(2, version)?;
    let t = Transformer {
        line: r1.line,
        from: i,
        to: j,
        ckt,
        name: r1.text(10, ""),
        cw: r1.int(4, "CW", Some(1))?,
        cz: r1.int(5, "CZ", Some(1))?,
        cm: r1.int(6, "CM", Some(1))?,
        mag: [
            r1.real(7, "MAG1", Some(0.0))?,
            r1.real(8, "MAG2", Some(0.0))?,
        ],
        stat: r1.int(11, "STAT", Some(1))?,
        r12: r2.real(0, "R1-2", Some(0.0))?,
        x12: r2.real(1, "X1-2", None)?,
        s_base12_mva: r2.real(2, "SBASE1-2", Some(100.0))?,
        windv1: r3.real(0, "WINDV1", Some(1.0))?,
        nomv1_kv: r3.real(1, "NOMV1", Some(0.0))?,
        ang1_deg: r3.real(2, "ANG1", Some(0.0))?,
        windv2: r4.real(0, "WINDV2", Some(1.0))?,
        nomv2_kv: r4.real(1, "NOMV2", Some(0.0))?,
    };
    Ok((t, 4))
}

fn switched_shunt(r: &Record<'_>, version: u32) -> Result<SwitchedShunt, PsseError> {
    // v34 adds NREG after SWREG: BINIT moves from field 10 to 11.
    let b = if version >= 34 { 10 } else { 9 };
    Ok(SwitchedShunt {
        line: r.line,
        bus: r.bus(0, "I")?,
        in_service: status(r, 3, "STAT")?,
        binit_mvar: r.real(b, "BINIT", Some(0.0))?,
    })
}
