//! A reader of VTK XML UnstructuredGrid files with raw appended data, written from the file
//! format's description and not from src/vtk: roxmltree parses the XML before the binary
//! block, each array is then cut from the block by its offset and UInt64 header and, under
//! `vtkZLibDataCompressor`, inflated block by block as VTK does. vtkio (the crate) cannot
//! read raw appended data: its XML parser stops at the first `<` byte in the binary.

use std::io::Read;
use std::path::Path;

/// One data array as read: name, type, components and little-endian bytes.
#[derive(Debug, Clone)]
pub struct Arr {
    pub name: String,
    pub ty: String,
    pub components: usize,
    pub bytes: Vec<u8>,
}

impl Arr {
    fn values<const N: usize, T>(&self, ty: &str, f: fn([u8; N]) -> T) -> Vec<T> {
        assert_eq!(self.ty, ty, "type of {}", self.name);
        assert_eq!(self.bytes.len() % N, 0);
        self.bytes
            .chunks_exact(N)
            .map(|c| f(c.try_into().unwrap()))
            .collect()
    }
    pub fn f32s(&self) -> Vec<f32> {
        self.values("Float32", f32::from_le_bytes)
    }
    pub fn i32s(&self) -> Vec<i32> {
        self.values("Int32", i32::from_le_bytes)
    }
    pub fn i64s(&self) -> Vec<i64> {
        self.values("Int64", i64::from_le_bytes)
    }
    pub fn u8s(&self) -> Vec<u8> {
        self.values("UInt8", u8::from_le_bytes)
    }
}

/// What a `.vtu` file holds.
#[derive(Debug)]
pub struct Grid {
    pub n_points: usize,
    pub n_cells: usize,
    pub compressed: bool,
    pub points: Arr,
    pub point_data: Vec<Arr>,
    pub cell_data: Vec<Arr>,
    pub connectivity: Vec<i64>,
    pub offsets: Vec<i64>,
    pub types: Vec<u8>,
}

impl Grid {
    pub fn point(&self, name: &str) -> &Arr {
        find(&self.point_data, name)
    }
    pub fn cell(&self, name: &str) -> &Arr {
        find(&self.cell_data, name)
    }
}

fn find<'a>(a: &'a [Arr], name: &str) -> &'a Arr {
    a.iter()
        .find(|x| x.name == name)
        .unwrap_or_else(|| panic!("no array {name:?}"))
}

fn u64_at(b: &[u8], at: usize) -> usize {
    u64::from_le_bytes(b[at..at + 8].try_into().unwrap()) as usize
}

/// The bytes of the array at `offset` of the appended block `data`, and where they end.
fn cut(data: &[u8], offset: usize, compressed: bool) -> (Vec<u8>, usize) {
    if !compressed {
        let n = u64_at(data, offset);
        let start = offset + 8;
        return (data[start..start + n].to_vec(), start + n);
    }
    let (nb, nu, np) = (
        u64_at(data, offset),
        u64_at(data, offset + 8),
        u64_at(data, offset + 16),
    );
    let sizes: Vec<usize> = (0..nb).map(|k| u64_at(data, offset + 24 + 8 * k)).collect();
    let mut at = offset + 24 + 8 * nb;
    let mut out = Vec::new();
    for (k, &nc) in sizes.iter().enumerate() {
        let want = if k + 1 == nb && np != 0 { np } else { nu };
        let mut block = Vec::new();
        flate2::read::ZlibDecoder::new(&data[at..at + nc])
            .read_to_end(&mut block)
            .unwrap();
        assert_eq!(block.len(), want, "block {k} of the array at {offset}");
        out.extend_from_slice(&block);
        at += nc;
    }
    (out, at)
}

/// Reads `path`, checking the header, the sizes of the arrays against the counts, and that
/// the binary block ends where its last array does.
pub fn read(path: &Path) -> Grid {
    let bytes = std::fs::read(path).unwrap();
    let tag = b"<AppendedData encoding=\"raw\">";
    let at = bytes
        .windows(tag.len())
        .position(|w| w == tag)
        .unwrap_or_else(|| panic!("{}: no raw appended data", path.display()));
    let head = std::str::from_utf8(&bytes[..at]).unwrap().to_string() + "</VTKFile>";
    let doc = roxmltree::Document::parse(&head).unwrap();
    let root = doc.root_element();
    assert_eq!(root.attribute("type"), Some("UnstructuredGrid"));
    assert_eq!(root.attribute("byte_order"), Some("LittleEndian"));
    assert_eq!(root.attribute("header_type"), Some("UInt64"));
    let compressed = match root.attribute("compressor") {
        None => false,
        Some("vtkZLibDataCompressor") => true,
        Some(c) => panic!("compressor {c}"),
    };
    let underscore = at
        + tag.len()
        + bytes[at + tag.len()..]
            .iter()
            .position(|&b| b == b'_')
            .unwrap();
    assert!(bytes[at + tag.len()..underscore]
        .iter()
        .all(|b| b.is_ascii_whitespace()));
    let data = &bytes[underscore + 1..];
    let piece = doc.descendants().find(|n| n.has_tag_name("Piece")).unwrap();
    let count = |a: &str| -> usize { piece.attribute(a).unwrap().parse().unwrap() };
    let (n_points, n_cells) = (count("NumberOfPoints"), count("NumberOfCells"));
    let mut end = 0;
    let mut arrays = |parent: &str, tuples: usize| -> Vec<Arr> {
        let Some(p) = piece.children().find(|n| n.has_tag_name(parent)) else {
            return Vec::new();
        };
        p.children()
            .filter(|n| n.has_tag_name("DataArray"))
            .map(|d| {
                assert_eq!(d.attribute("format"), Some("appended"));
                let ty = d.attribute("type").unwrap().to_string();
                let components: usize = d
                    .attribute("NumberOfComponents")
                    .map_or(1, |c| c.parse().unwrap());
                let offset: usize = d.attribute("offset").unwrap().parse().unwrap();
                let (b, e) = cut(data, offset, compressed);
                end = end.max(e);
                let size = match ty.as_str() {
                    "Float32" | "Int32" => 4,
                    "Int64" => 8,
                    "UInt8" => 1,
                    t => panic!("type {t}"),
                };
                let name = d.attribute("Name").unwrap().to_string();
                let want = match name.as_str() {
                    "connectivity" => b.len() / size,
                    "types" | "offsets" => n_cells,
                    _ => tuples * components,
                };
                assert_eq!(b.len(), want * size, "size of {name}");
                Arr {
                    name,
                    ty,
                    components,
                    bytes: b,
                }
            })
            .collect()
    };
    let point_data = arrays("PointData", n_points);
    let cell_data = arrays("CellData", n_cells);
    let points = arrays("Points", n_points).remove(0);
    assert_eq!(points.components, 3);
    let cells = arrays("Cells", n_cells);
    assert_eq!(
        &data[end..],
        b"\n  </AppendedData>\n</VTKFile>\n",
        "the binary block ends with its last array"
    );
    let c = |name: &str| cells.iter().find(|a| a.name == name).unwrap().clone();
    let offsets = c("offsets").i64s();
    let connectivity = c("connectivity").i64s();
    assert_eq!(
        offsets.last().copied().unwrap_or(0) as usize,
        connectivity.len()
    );
    Grid {
        n_points,
        n_cells,
        compressed,
        points,
        point_data,
        cell_data,
        connectivity,
        offsets,
        types: c("types").u8s(),
    }
}
