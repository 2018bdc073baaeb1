//! The XDMF sidecar: ParaView (and VisIt) open the snapshots of a run's HDF5 file as
//! a time series of point clouds with `radius`, `velocity` and `spin` fields.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use super::IoError;

/// Writes `<stem>.xdmf` next to the complete file at `h5` (referenced by its file
/// name, so the pair can be moved together) and returns its path.
pub fn write_sidecar(h5: &Path) -> Result<PathBuf, IoError> {
    let e = |x: hdf5::Error| IoError::Hdf5 {
        path: h5.display().to_string(),
        message: x.to_string(),
    };
    let file = super::file::open(h5).map_err(e)?;
    let sg = file.group("snapshots").map_err(e)?;
    let names = super::file::by_number(sg.member_names().map_err(e)?);
    let href = h5
        .file_name()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default();
    let href = xml_escape(&href);
    let mut x = String::new();
    x.push_str("<?xml version=\"1.0\" ?>\n<Xdmf Version=\"3.0\">\n  <Domain>\n");
    x.push_str(
        "    <Grid Name=\"snapshots\" GridType=\"Collection\" CollectionType=\"Temporal\">\n",
    );
    for n in &names {
        let g = sg.group(n).map_err(e)?;
        let time: f64 = g.attr("time").map_err(e)?.read_scalar().map_err(e)?;
        let strain: f64 = g
            .attr("axial_strain")
            .map_err(e)?
            .read_scalar()
            .map_err(e)?;
        let step: i64 = g.attr("step").map_err(e)?.read_scalar().map_err(e)?;
        let label = super::file::get_str(&g, "label").map_err(e)?;
        let np = g.dataset("particles/radius").map_err(e)?.size();
        let base = format!("{href}:/snapshots/{n}/particles");
        let _ = write!(
            x,
            "      <Grid Name=\"{n}\" GridType=\"Uniform\">\n        <Time Value=\"{time:e}\"/>\n        <Topology TopologyType=\"Polyvertex\" NumberOfElements=\"{np}\" NodesPerElement=\"1\"/>\n        <Geometry GeometryType=\"XY\">\n          <DataItem Dimensions=\"{np} 2\" NumberType=\"Float\" Precision=\"8\" Format=\"HDF\">{base}/position</DataItem>\n        </Geometry>\n"
        );
        // What the snapshot is, for the reader's information panel: its label, step
        // and axial strain from the reference state (NaN before it).
        let _ = write!(
            x,
            "        <Information Name=\"label\" Value=\"{}\"/>\n        <Information Name=\"step\" Value=\"{step}\"/>\n        <Information Name=\"axial_strain\" Value=\"{strain:e}\"/>\n",
            xml_escape(&label)
        );
        for (name, kind, dims, ds) in [
            ("radius", "Scalar", format!("{np}"), "radius"),
            ("velocity", "Vector", format!("{np} 2"), "velocity"),
            ("spin", "Scalar", format!("{np}"), "spin"),
        ] {
            let _ = write!(
                x,
                "        <Attribute Name=\"{name}\" AttributeType=\"{kind}\" Center=\"Node\">\n          <DataItem Dimensions=\"{dims}\" NumberType=\"Float\" Precision=\"8\" Format=\"HDF\">{base}/{ds}</DataItem>\n        </Attribute>\n"
            );
        }
        x.push_str("      </Grid>\n");
    }
    x.push_str("    </Grid>\n  </Domain>\n</Xdmf>\n");
    let out = sidecar_path(h5);
    std::fs::write(&out, x).map_err(|err| IoError::Create {
        path: out.display().to_string(),
        message: err.to_string(),
    })?;
    Ok(out)
}

/// The sidecar of the run file at `h5`: `<stem>.xdmf` next to it.
pub fn sidecar_path(h5: &Path) -> PathBuf {
    h5.with_extension("xdmf")
}

fn xml_escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}
