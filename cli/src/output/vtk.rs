//! VTK XML PolyData snapshots (`.vtp`, ASCII) of a 2D disk assembly and the `.pvd` collection
//! that strings them into a time series, so a run opens in ParaView the way DEM users expect:
//! disks as points (glyph them by `radius`), bonds as lines coloured by `bond_kind`.
//!
//! Written directly rather than through a crate such as `vtkio`: the format needed here is a
//! few fixed elements, and the XML is shorter than the glue to a general VTK model would be.
//!
//! Numbers are written in shortest round-trip form, so a snapshot reloads bit for bit. A disk
//! with any non-finite field is left out (ParaView would show it at an absurd place or break
//! the colour range), and so is every bond that touches a left-out or non-existent disk.

use std::fmt::Write;

/// One disk of a snapshot, in SI units.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SnapshotDisk {
    /// Centre x (m).
    pub x: f64,
    /// Centre y (m).
    pub y: f64,
    /// Radius (m).
    pub r: f64,
    /// Velocity x (m/s).
    pub vx: f64,
    /// Velocity y (m/s).
    pub vy: f64,
    /// Rotation angle (rad).
    pub rot: f64,
    /// Angular velocity (rad/s).
    pub spin: f64,
}

/// One bond between disks `i` and `j` (indices into the disk slice).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct SnapshotBond {
    /// Index of the first disk.
    pub i: u32,
    /// Index of the second disk.
    pub j: u32,
    /// 1 intact, 2 broken in tension, 3 broken in shear; other values are written as given.
    pub kind: u8,
}

/// Kind written for the vertex cells: a PolyData's cell data covers the verts and the lines
/// together (verts first), so every disk's vertex cell gets this value, and thresholding
/// `bond_kind` at 1 or more keeps the bonds alone.
pub const VERT_KIND: u8 = 0;

/// Renders one snapshot as a complete `.vtp` file at simulation time `time` (s).
///
/// Points are the disk centres (z = 0), each also a vertex cell, with point data `radius`,
/// `velocity` (3 components, z = 0), `rotation` and `spin`; bonds are line cells between the
/// two centres. Cell data `bond_kind` is [`VERT_KIND`] for the vertex cells, then the bond
/// kinds. `time` is stored as the `TimeValue` field (left out when not finite).
pub fn vtp(disks: &[SnapshotDisk], bonds: &[SnapshotBond], time: f64) -> String {
    let (kept, new_index) = kept_disks(disks, |d| {
        [d.x, d.y, d.r, d.vx, d.vy, d.rot, d.spin]
            .iter()
            .all(|v| v.is_finite())
    });
    let lookup = |i: u32| lookup(&new_index, i);
    let lines: Vec<(usize, usize, u8)> = bonds
        .iter()
        .filter_map(|b| Some((lookup(b.i)?, lookup(b.j)?, b.kind)))
        .collect();

    let mut s = String::with_capacity(200 + kept.len() * 160 + lines.len() * 24);
    s.push_str("<?xml version=\"1.0\"?>\n");
    s.push_str("<VTKFile type=\"PolyData\" version=\"0.1\" byte_order=\"LittleEndian\">\n");
    s.push_str("  <PolyData>\n");
    if time.is_finite() {
        s.push_str("    <FieldData>\n");
        s.push_str(
            "      <DataArray type=\"Float64\" Name=\"TimeValue\" NumberOfTuples=\"1\" format=\"ascii\">",
        );
        push_num(&mut s, time);
        s.push_str("</DataArray>\n");
        s.push_str("    </FieldData>\n");
    }
    let _ = writeln!(
        s,
        "    <Piece NumberOfPoints=\"{n}\" NumberOfVerts=\"{n}\" NumberOfLines=\"{m}\" \
         NumberOfStrips=\"0\" NumberOfPolys=\"0\">",
        n = kept.len(),
        m = lines.len()
    );

    s.push_str("      <PointData Scalars=\"radius\" Vectors=\"velocity\">\n");
    float_array(&mut s, "radius", kept.iter().map(|d| [d.r]));
    float_array(&mut s, "velocity", kept.iter().map(|d| [d.vx, d.vy, 0.0]));
    float_array(&mut s, "rotation", kept.iter().map(|d| [d.rot]));
    float_array(&mut s, "spin", kept.iter().map(|d| [d.spin]));
    s.push_str("      </PointData>\n");

    s.push_str("      <CellData Scalars=\"bond_kind\">\n");
    let kinds = (0..kept.len())
        .map(|_| VERT_KIND)
        .chain(lines.iter().map(|l| l.2));
    u8_array(&mut s, "bond_kind", kinds);
    cells_end_and_points(&mut s, kept.iter().map(|d| [d.x, d.y, 0.0]));

    s.push_str("      <Verts>\n");
    int_array(&mut s, "connectivity", 0..kept.len());
    int_array(&mut s, "offsets", 1..=kept.len());
    s.push_str("      </Verts>\n");

    lines_and_close(&mut s, lines.iter().map(|l| (l.0, l.1)));
    s
}

/// The force at one disk-disk contact or bond, N per metre of thickness.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SnapshotForce {
    /// Index of the first disk.
    pub i: u32,
    /// Index of the second disk.
    pub j: u32,
    /// Normal force, compression positive.
    pub normal: f64,
    /// Shear force on `i`, along the normal (i to j) turned a quarter turn anticlockwise.
    pub shear: f64,
    /// Whether the pair holds an intact bond.
    pub bonded: bool,
}

/// Renders the contact forces of a snapshot as a second `.vtp` (the force chains): the disk
/// centres as points, one line cell per touching or bonded pair, with cell data
/// `normal_force` (compression positive), `shear_force` and `bonded` (0 or 1). Forces are in
/// N per metre of thickness (2D disks are unit-thickness cylinders), as the file's comment
/// says. Field data: `TimeValue` (s), `AxialStrain` and `WallForce`, the force the disks
/// exert on each wall (`fx fy` per wall, N/m; for the compression test bottom platen, right
/// wall, top platen, left wall). Non-finite disks are left out with their pairs, and so are
/// non-finite forces.
pub fn forces_vtp(
    disks: &[SnapshotDisk],
    forces: &[SnapshotForce],
    walls: &[[f64; 2]],
    time: f64,
    axial_strain: f64,
) -> String {
    let (kept, new_index) = kept_disks(disks, |d| [d.x, d.y].iter().all(|v| v.is_finite()));
    let lookup = |i: u32| lookup(&new_index, i);
    let lines: Vec<(usize, usize, &SnapshotForce)> = forces
        .iter()
        .filter(|f| f.normal.is_finite() && f.shear.is_finite())
        .filter_map(|f| Some((lookup(f.i)?, lookup(f.j)?, f)))
        .collect();

    let mut s = String::with_capacity(400 + kept.len() * 40 + lines.len() * 60);
    s.push_str("<?xml version=\"1.0\"?>\n");
    s.push_str("<!-- dem contact forces: N per metre of thickness (2D, unit-thickness disks); normal_force compression positive -->\n");
    s.push_str("<VTKFile type=\"PolyData\" version=\"0.1\" byte_order=\"LittleEndian\">\n");
    s.push_str("  <PolyData>\n");
    s.push_str("    <FieldData>\n");
    let field = |s: &mut String, name: &str, values: &[f64], comps: usize| {
        let _ = write!(
            s,
            "      <DataArray type=\"Float64\" Name=\"{name}\" NumberOfTuples=\"{}\"",
            values.len() / comps.max(1)
        );
        if comps > 1 {
            let _ = write!(s, " NumberOfComponents=\"{comps}\"");
        }
        s.push_str(" format=\"ascii\">");
        for (k, v) in values.iter().enumerate() {
            if k > 0 {
                s.push(' ');
            }
            push_num(s, if v.is_finite() { *v } else { 0.0 });
        }
        s.push_str("</DataArray>\n");
    };
    if time.is_finite() {
        field(&mut s, "TimeValue", &[time], 1);
    }
    if axial_strain.is_finite() {
        field(&mut s, "AxialStrain", &[axial_strain], 1);
    }
    if !walls.is_empty() {
        let flat: Vec<f64> = walls.iter().flatten().copied().collect();
        field(&mut s, "WallForce", &flat, 2);
    }
    s.push_str("    </FieldData>\n");
    let _ = writeln!(
        s,
        "    <Piece NumberOfPoints=\"{}\" NumberOfVerts=\"0\" NumberOfLines=\"{}\" \
         NumberOfStrips=\"0\" NumberOfPolys=\"0\">",
        kept.len(),
        lines.len()
    );
    s.push_str("      <CellData Scalars=\"normal_force\">\n");
    float_array(&mut s, "normal_force", lines.iter().map(|l| [l.2.normal]));
    float_array(&mut s, "shear_force", lines.iter().map(|l| [l.2.shear]));
    u8_array(&mut s, "bonded", lines.iter().map(|l| u8::from(l.2.bonded)));
    cells_end_and_points(&mut s, kept.iter().map(|d| [d.x, d.y, 0.0]));
    lines_and_close(&mut s, lines.iter().map(|l| (l.0, l.1)));
    s
}

/// Renders the `.pvd` collection of a time series: one `DataSet` per `(time, file)` entry,
/// the file name relative to the `.pvd` itself. Entries with a non-finite time are left out.
pub fn pvd(entries: &[(f64, String)]) -> String {
    let parts: Vec<(f64, u32, String)> = entries.iter().map(|(t, f)| (*t, 0, f.clone())).collect();
    pvd_parts(&parts)
}

/// [`pvd`] with a part number per entry: the files of one time with different parts (a
/// snapshot's disks and its forces) open in ParaView as blocks of one data set.
pub fn pvd_parts(entries: &[(f64, u32, String)]) -> String {
    let mut s = String::with_capacity(160 + entries.len() * 80);
    s.push_str("<?xml version=\"1.0\"?>\n");
    s.push_str("<VTKFile type=\"Collection\" version=\"0.1\" byte_order=\"LittleEndian\">\n");
    s.push_str("  <Collection>\n");
    for (time, part, file) in entries {
        if !time.is_finite() {
            continue;
        }
        s.push_str("    <DataSet timestep=\"");
        push_num(&mut s, *time);
        let _ = write!(s, "\" group=\"\" part=\"{part}\" file=\"");
        push_escaped(&mut s, file);
        s.push_str("\"/>\n");
    }
    s.push_str("  </Collection>\n");
    s.push_str("</VTKFile>\n");
    s
}

/// Shortest round-trip text of a finite `v`; exponent form outside the range where plain
/// decimals stay short, since `{}` writes 1e-20 with twenty zeros.
fn push_num(s: &mut String, v: f64) {
    let a = v.abs();
    let _ = if v == 0.0 {
        write!(s, "0")
    } else if (1e-5..1e15).contains(&a) {
        write!(s, "{v}")
    } else {
        write!(s, "{v:e}")
    };
}

fn open_array(s: &mut String, ty: &str, name: &str, components: usize) {
    let _ = write!(s, "        <DataArray type=\"{ty}\" Name=\"{name}\"");
    if components > 1 {
        let _ = write!(s, " NumberOfComponents=\"{components}\"");
    }
    s.push_str(" format=\"ascii\">\n");
}

/// A one-component UInt8 array (bond kinds, flags), 32 to a row.
fn u8_array(s: &mut String, name: &str, values: impl Iterator<Item = u8>) {
    integer_array(s, "UInt8", name, values, 32);
}

/// A one-component integer array of VTK type `ty`, `per_row` values to a row.
fn integer_array<T: std::fmt::Display>(
    s: &mut String,
    ty: &str,
    name: &str,
    values: impl Iterator<Item = T>,
    per_row: usize,
) {
    open_array(s, ty, name, 1);
    push_rows(s, values, per_row, |s, v| {
        let _ = write!(s, "{v}");
    });
    close_array(s);
}

/// Ends the cell data and writes the points (the disks' centres): what every snapshot file
/// writes between its cell arrays and its cells.
fn cells_end_and_points(s: &mut String, xyz: impl Iterator<Item = [f64; 3]>) {
    s.push_str("      </CellData>\n");
    s.push_str("      <Points>\n");
    float_array(s, "Points", xyz);
    s.push_str("      </Points>\n");
}

fn close_array(s: &mut String) {
    s.push_str("        </DataArray>\n");
}

/// Writes the values `per_row` to a line, so that big arrays stay readable in an editor.
fn push_rows<T>(
    s: &mut String,
    values: impl Iterator<Item = T>,
    per_row: usize,
    mut put: impl FnMut(&mut String, T),
) {
    let mut col = 0;
    for v in values {
        if col == 0 {
            s.push_str("          ");
        } else {
            s.push(' ');
        }
        put(s, v);
        col += 1;
        if col == per_row {
            s.push('\n');
            col = 0;
        }
    }
    if col != 0 {
        s.push('\n');
    }
}

/// One tuple of `N` components a line.
fn float_array<const N: usize>(s: &mut String, name: &str, tuples: impl Iterator<Item = [f64; N]>) {
    open_array(s, "Float64", name, N);
    let rows = if N == 1 { 8 } else { 1 };
    push_rows(s, tuples, rows, |s, t| {
        for (c, v) in t.iter().enumerate() {
            if c > 0 {
                s.push(' ');
            }
            push_num(s, *v);
        }
    });
    close_array(s);
}

/// The disks a file can show (`ok`), and each disk's index among them (`usize::MAX` when left
/// out), so a line whose end was left out is dropped instead of pointing at another disk.
fn kept_disks(
    disks: &[SnapshotDisk],
    ok: impl Fn(&SnapshotDisk) -> bool,
) -> (Vec<&SnapshotDisk>, Vec<usize>) {
    let mut new_index = vec![usize::MAX; disks.len()];
    let mut kept: Vec<&SnapshotDisk> = Vec::with_capacity(disks.len());
    for (k, d) in disks.iter().enumerate() {
        if ok(d) {
            new_index[k] = kept.len();
            kept.push(d);
        }
    }
    (kept, new_index)
}

/// Disk `i`'s index among the kept ones, or None when it was left out.
fn lookup(new_index: &[usize], i: u32) -> Option<usize> {
    new_index
        .get(i as usize)
        .copied()
        .filter(|&k| k != usize::MAX)
}

/// The line cells (two points each) and the end of the file, as both snapshot files end.
fn lines_and_close(s: &mut String, lines: impl Iterator<Item = (usize, usize)> + Clone) {
    let n = lines.clone().count();
    s.push_str("      <Lines>\n");
    int_array(s, "connectivity", lines.flat_map(|(a, b)| [a, b]));
    int_array(s, "offsets", (1..=n).map(|k| 2 * k));
    s.push_str("      </Lines>\n");
    s.push_str("    </Piece>\n");
    s.push_str("  </PolyData>\n");
    s.push_str("</VTKFile>\n");
}

fn int_array(s: &mut String, name: &str, values: impl Iterator<Item = usize>) {
    integer_array(s, "Int64", name, values, 16);
}

/// Escapes a file name for an attribute: markup characters as entities (the SVG writers'
/// helper), and what XML 1.0 cannot represent even as a reference as `_`.
fn push_escaped(s: &mut String, text: &str) {
    let safe: String = text
        .chars()
        .map(|c| match c {
            '\u{0}'..='\u{1f}' | '\u{7f}' | '\u{fffe}' | '\u{ffff}' => '_',
            c => c,
        })
        .collect();
    crate::output::xml::push_escaped(s, &safe);
}

#[cfg(test)]
mod tests {
    use super::*;

    fn bond(i: u32, j: u32, kind: u8) -> SnapshotBond {
        SnapshotBond { i, j, kind }
    }

    fn disk(x: f64, y: f64) -> SnapshotDisk {
        SnapshotDisk {
            x,
            y,
            r: 0.5e-3,
            vx: 0.1,
            vy: -0.2,
            rot: 0.3,
            spin: 4.0,
        }
    }

    fn parse(text: &str) -> roxmltree::Document<'_> {
        let doc = roxmltree::Document::parse(text).expect("well-formed XML");
        let lower = text.to_ascii_lowercase();
        assert!(!lower.contains("nan") && !lower.contains("inf"), "{text}");
        doc
    }

    fn array(doc: &roxmltree::Document, parent: &str, name: &str) -> Vec<f64> {
        let node = doc
            .descendants()
            .filter(|n| n.has_tag_name(parent))
            .flat_map(|p| p.children())
            .find(|n| n.has_tag_name("DataArray") && n.attribute("Name") == Some(name))
            .unwrap_or_else(|| panic!("no {parent}/{name}"));
        node.text()
            .unwrap_or("")
            .split_whitespace()
            .map(|t| t.parse().unwrap())
            .collect()
    }

    fn piece_attr(doc: &roxmltree::Document, attr: &str) -> usize {
        doc.descendants()
            .find(|n| n.has_tag_name("Piece"))
            .and_then(|n| n.attribute(attr))
            .unwrap()
            .parse()
            .unwrap()
    }

    #[test]
    fn snapshot_has_points_verts_lines_and_data() {
        let disks = [disk(0.0, 0.0), disk(1e-3, 0.0), disk(0.5e-3, 0.866e-3)];
        let bonds = [bond(0, 1, 1), bond(1, 2, 2), bond(2, 0, 3), bond(0, 2, 1)];
        let text = vtp(&disks, &bonds, 0.125);
        assert!(text
            .contains("<VTKFile type=\"PolyData\" version=\"0.1\" byte_order=\"LittleEndian\">"));
        let doc = parse(&text);
        assert_eq!(piece_attr(&doc, "NumberOfPoints"), disks.len());
        assert_eq!(piece_attr(&doc, "NumberOfVerts"), disks.len());
        assert_eq!(piece_attr(&doc, "NumberOfLines"), bonds.len());

        assert_eq!(array(&doc, "Points", "Points").len(), 3 * disks.len());
        assert_eq!(array(&doc, "PointData", "radius"), vec![0.5e-3; 3]);
        assert_eq!(array(&doc, "PointData", "velocity")[..3], [0.1, -0.2, 0.0]);
        assert_eq!(array(&doc, "PointData", "rotation").len(), 3);
        assert_eq!(array(&doc, "PointData", "spin").len(), 3);
        assert_eq!(
            array(&doc, "CellData", "bond_kind"),
            vec![0.0, 0.0, 0.0, 1.0, 2.0, 3.0, 1.0]
        );
        assert_eq!(array(&doc, "Verts", "offsets"), vec![1.0, 2.0, 3.0]);
        assert_eq!(
            array(&doc, "Lines", "connectivity"),
            vec![0.0, 1.0, 1.0, 2.0, 2.0, 0.0, 0.0, 2.0]
        );
        assert_eq!(array(&doc, "Lines", "offsets"), vec![2.0, 4.0, 6.0, 8.0]);
        assert_eq!(array(&doc, "FieldData", "TimeValue"), vec![0.125]);
    }

    #[test]
    fn numbers_round_trip_exactly() {
        let v = [
            0.1 + 0.2,
            1.0 / 3.0,
            -2.5e-9,
            7.0e20,
            f64::MIN_POSITIVE,
            f64::MAX,
        ];
        let disks: Vec<SnapshotDisk> = v.iter().map(|&x| disk(x, -x)).collect();
        let doc_text = vtp(&disks, &[], 0.0);
        let doc = parse(&doc_text);
        let pts = array(&doc, "Points", "Points");
        for (k, &x) in v.iter().enumerate() {
            assert_eq!(pts[3 * k], x);
            assert_eq!(pts[3 * k + 1], -x);
        }
    }

    #[test]
    fn non_finite_disks_and_dangling_bonds_are_dropped() {
        let mut bad = disk(1.0, 1.0);
        bad.spin = f64::NAN;
        let mut worse = disk(f64::INFINITY, 0.0);
        worse.r = f64::NEG_INFINITY;
        let disks = [disk(0.0, 0.0), bad, disk(2.0, 0.0), worse];
        let bonds = [
            bond(0, 1, 1),
            bond(0, 2, 2),
            bond(2, 99, 3),
            SnapshotBond {
                i: u32::MAX,
                j: 0,
                kind: 3,
            },
        ];
        let text = vtp(&disks, &bonds, f64::NAN);
        let doc = parse(&text);
        assert_eq!(piece_attr(&doc, "NumberOfPoints"), 2);
        assert_eq!(piece_attr(&doc, "NumberOfLines"), 1);
        assert_eq!(array(&doc, "Lines", "connectivity"), vec![0.0, 1.0]);
        assert_eq!(array(&doc, "CellData", "bond_kind"), vec![0.0, 0.0, 2.0]);
        assert!(!text.contains("TimeValue"));
    }

    #[test]
    fn empty_snapshot_is_valid() {
        let text = vtp(&[], &[], 0.0);
        let doc = parse(&text);
        assert_eq!(piece_attr(&doc, "NumberOfPoints"), 0);
        assert_eq!(piece_attr(&doc, "NumberOfLines"), 0);
    }

    #[test]
    fn collection_lists_finite_entries() {
        let entries = vec![
            (0.0, "snap_0000.vtp".to_string()),
            (f64::INFINITY, "skip.vtp".to_string()),
            (1.5e-3, "a&b \"c\".vtp".to_string()),
        ];
        let text = pvd(&entries);
        let doc = parse(&text);
        let sets: Vec<(f64, String)> = doc
            .descendants()
            .filter(|n| n.has_tag_name("DataSet"))
            .map(|n| {
                (
                    n.attribute("timestep").unwrap().parse().unwrap(),
                    n.attribute("file").unwrap().to_string(),
                )
            })
            .collect();
        assert_eq!(
            sets,
            vec![
                (0.0, "snap_0000.vtp".to_string()),
                (1.5e-3, "a&b \"c\".vtp".to_string())
            ]
        );
        parse(&pvd(&[]));
    }

    #[test]
    fn forces_file_has_a_line_per_pair_with_its_forces() {
        let disks = [disk(0.0, 0.0), disk(1e-3, 0.0), disk(f64::NAN, 0.0)];
        let forces = [
            SnapshotForce {
                i: 0,
                j: 1,
                normal: 12.5,
                shear: -0.25,
                bonded: true,
            },
            // To a left-out disk, and a non-finite force: both left out.
            SnapshotForce {
                i: 1,
                j: 2,
                normal: 1.0,
                shear: 0.0,
                bonded: false,
            },
            SnapshotForce {
                i: 0,
                j: 1,
                normal: f64::NAN,
                shear: 0.0,
                bonded: false,
            },
        ];
        let text = forces_vtp(&disks, &forces, &[[1.0, -2.0], [3.0, 4.0]], 0.5, 1e-3);
        let doc = parse(&text);
        assert!(text.contains("N per metre of thickness"));
        assert_eq!(piece_attr(&doc, "NumberOfLines"), 1);
        assert_eq!(array(&doc, "CellData", "normal_force"), vec![12.5]);
        assert_eq!(array(&doc, "CellData", "shear_force"), vec![-0.25]);
        assert_eq!(array(&doc, "CellData", "bonded"), vec![1.0]);
        assert_eq!(
            array(&doc, "FieldData", "WallForce"),
            vec![1.0, -2.0, 3.0, 4.0]
        );
        assert_eq!(array(&doc, "FieldData", "AxialStrain"), vec![1e-3]);
    }
}
