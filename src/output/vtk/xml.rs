//! A small writer of VTK XML UnstructuredGrid files (`.vtu`): the XML describes the arrays,
//! their bytes follow it in one `<AppendedData encoding="raw">` block, each array behind a
//! UInt64 header, little-endian, optionally zlib-compressed (`vtkZLibDataCompressor`).
//!
//! Uncompressed, an array is `[n_bytes: u64][bytes]`. Compressed, it is one zlib block:
//! `[1: u64][n_bytes: u64][n_bytes: u64][n_compressed: u64][zlib stream]` (blocks, block
//! size, size of the last block, compressed size of each block). VTK takes any block size;
//! one block per array keeps readers that join blocks into one stream (vtkio) right.

use std::io::Write;

/// The scalar types cbdem writes, by their VTK names.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Scalar {
    F32,
    I32,
    I64,
    U8,
}

impl Scalar {
    pub fn vtk_name(self) -> &'static str {
        match self {
            Scalar::F32 => "Float32",
            Scalar::I32 => "Int32",
            Scalar::I64 => "Int64",
            Scalar::U8 => "UInt8",
        }
    }
}

/// One data array: its name, type, components per tuple and little-endian bytes.
#[derive(Debug, Clone)]
pub struct Array {
    pub name: &'static str,
    pub ty: Scalar,
    pub components: usize,
    pub bytes: Vec<u8>,
}

impl Array {
    pub fn f32(name: &'static str, components: usize, v: impl IntoIterator<Item = f32>) -> Array {
        let bytes = v.into_iter().flat_map(f32::to_le_bytes).collect();
        Array {
            name,
            ty: Scalar::F32,
            components,
            bytes,
        }
    }

    pub fn i32(name: &'static str, v: impl IntoIterator<Item = i32>) -> Array {
        let bytes = v.into_iter().flat_map(i32::to_le_bytes).collect();
        Array {
            name,
            ty: Scalar::I32,
            components: 1,
            bytes,
        }
    }

    pub fn i64(name: &'static str, v: impl IntoIterator<Item = i64>) -> Array {
        let bytes = v.into_iter().flat_map(i64::to_le_bytes).collect();
        Array {
            name,
            ty: Scalar::I64,
            components: 1,
            bytes,
        }
    }

    pub fn u8(name: &'static str, v: impl IntoIterator<Item = u8>) -> Array {
        Array {
            name,
            ty: Scalar::U8,
            components: 1,
            bytes: v.into_iter().collect(),
        }
    }
}

/// An unstructured grid of one cell type: points (x, y, z), cells as point lists.
#[derive(Debug, Clone)]
pub struct Grid {
    /// Float32 × 3.
    pub points: Array,
    pub n_points: usize,
    /// Point indices of every cell, one cell after another.
    pub connectivity: Vec<i64>,
    /// End of each cell in `connectivity`.
    pub offsets: Vec<i64>,
    /// VTK cell type of every cell (1 vertex, 3 line).
    pub cell_type: u8,
    pub point_data: Vec<Array>,
    pub cell_data: Vec<Array>,
}

/// VTK cell types.
pub const VTK_VERTEX: u8 = 1;
pub const VTK_LINE: u8 = 3;

/// The appended block: every array's header and bytes, one after another.
struct Appended {
    bytes: Vec<u8>,
    compress: bool,
}

impl Appended {
    /// Appends `data` and returns its offset from the start of the block.
    fn push(&mut self, data: &[u8]) -> usize {
        let at = self.bytes.len();
        let n = data.len() as u64;
        if !self.compress {
            self.bytes.extend_from_slice(&n.to_le_bytes());
            self.bytes.extend_from_slice(data);
            return at;
        }
        if data.is_empty() {
            self.bytes.extend_from_slice(&[0u8; 24]);
            return at;
        }
        let mut z = flate2::write::ZlibEncoder::new(
            Vec::with_capacity(data.len() / 2),
            flate2::Compression::fast(),
        );
        z.write_all(data).expect("writing into memory");
        let packed = z.finish().expect("writing into memory");
        for h in [1, n, n, packed.len() as u64] {
            self.bytes.extend_from_slice(&h.to_le_bytes());
        }
        self.bytes.extend_from_slice(&packed);
        at
    }
}

fn data_array(xml: &mut String, a: &Array, offset: usize) {
    xml.push_str(&format!(
        "        <DataArray type=\"{}\" Name=\"{}\" NumberOfComponents=\"{}\" format=\"appended\" offset=\"{offset}\"/>\n",
        a.ty.vtk_name(),
        a.name,
        a.components
    ));
}

/// The `.vtu` file of `grid`. The first point array is marked as the scalars, the first
/// three-component one as the vectors, for readers that want one of each.
pub fn unstructured_grid(grid: &Grid, compress: bool) -> Vec<u8> {
    let n_cells = grid.offsets.len();
    let mut app = Appended {
        bytes: Vec::new(),
        compress,
    };
    let compressor = if compress {
        " compressor=\"vtkZLibDataCompressor\""
    } else {
        ""
    };
    let mut xml = format!(
        "<?xml version=\"1.0\"?>\n<VTKFile type=\"UnstructuredGrid\" version=\"1.0\" byte_order=\"LittleEndian\" header_type=\"UInt64\"{compressor}>\n  <UnstructuredGrid>\n    <Piece NumberOfPoints=\"{}\" NumberOfCells=\"{n_cells}\">\n",
        grid.n_points
    );
    let section = |xml: &mut String, app: &mut Appended, tag: &str, arrays: &[Array]| {
        let scalars = arrays.iter().find(|a| a.components == 1);
        let vectors = arrays.iter().find(|a| a.components == 3);
        xml.push_str(&format!("      <{tag}"));
        if let Some(a) = scalars {
            xml.push_str(&format!(" Scalars=\"{}\"", a.name));
        }
        if let Some(a) = vectors {
            xml.push_str(&format!(" Vectors=\"{}\"", a.name));
        }
        xml.push_str(">\n");
        for a in arrays {
            let at = app.push(&a.bytes);
            data_array(xml, a, at);
        }
        xml.push_str(&format!("      </{tag}>\n"));
    };
    section(&mut xml, &mut app, "PointData", &grid.point_data);
    section(&mut xml, &mut app, "CellData", &grid.cell_data);
    xml.push_str("      <Points>\n");
    let at = app.push(&grid.points.bytes);
    data_array(&mut xml, &grid.points, at);
    xml.push_str("      </Points>\n      <Cells>\n");
    let cells = [
        Array::i64("connectivity", grid.connectivity.iter().copied()),
        Array::i64("offsets", grid.offsets.iter().copied()),
        Array::u8("types", std::iter::repeat_n(grid.cell_type, n_cells)),
    ];
    for a in &cells {
        let at = app.push(&a.bytes);
        data_array(&mut xml, a, at);
    }
    xml.push_str("      </Cells>\n    </Piece>\n  </UnstructuredGrid>\n  <AppendedData encoding=\"raw\">\n   _");
    let mut out = xml.into_bytes();
    out.extend_from_slice(&app.bytes);
    out.extend_from_slice(b"\n  </AppendedData>\n</VTKFile>\n");
    out
}
