//! Rows and their Arrow layout: the common columns (job_id, the eleven parameters, status,
//! message), the kind's columns, and the time-series table.

use arrow::array::{
    ArrayRef, BooleanBuilder, Float64Builder, RecordBatch, StringBuilder, UInt32Builder,
    UInt64Builder,
};
use arrow::datatypes::{DataType as ArrowType, Field, Schema, SchemaRef};
use model::{PARAM_NAMES, Params};
use std::sync::Arc;

/// Logical type of a kind column (all kind columns are nullable).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum DataType {
    /// 64-bit float.
    F64,
    /// Unsigned 32-bit integer.
    U32,
    /// Unsigned 64-bit integer.
    U64,
    /// Boolean.
    Bool,
    /// UTF-8 string.
    Str,
}

/// A kind column.
#[derive(Clone, Debug, PartialEq)]
pub struct Column {
    /// Column name.
    pub name: &'static str,
    /// Its type.
    pub ty: DataType,
}

impl Column {
    /// A nullable column.
    pub fn new(name: &'static str, ty: DataType) -> Self {
        Self { name, ty }
    }
}

/// One value of a kind column.
#[derive(Clone, Debug, PartialEq)]
pub enum Cell {
    /// A float (or null).
    F64(Option<f64>),
    /// A u32 (or null).
    U32(Option<u32>),
    /// A u64 (or null).
    U64(Option<u64>),
    /// A boolean (or null).
    Bool(Option<bool>),
    /// A string (or null).
    Str(Option<String>),
    /// Null, whatever the column type.
    Null,
}

/// One output row.
#[derive(Clone, Debug, PartialEq)]
pub struct Row {
    /// The parameters in the order of [`PARAM_NAMES`].
    pub params: [f64; 11],
    /// "ok" or a failure class.
    pub status: &'static str,
    /// Empty when ok, else why not.
    pub message: String,
    /// The kind's cells, in the order of its columns.
    pub cells: Vec<Cell>,
}

/// Everything one job produced.
#[derive(Clone, Debug, PartialEq)]
pub struct JobOutput {
    /// The job id.
    pub job_id: u64,
    /// Its rows (at least one).
    pub rows: Vec<Row>,
    /// Sampled (τ, x, u, z), for kinds with a time series.
    pub timeseries: Vec<[f64; 4]>,
    /// Rows of the `segments/` table (per-segment summaries of a schedule).
    pub segments: Vec<Row>,
}

impl JobOutput {
    /// No rows yet.
    pub fn empty(job_id: u64) -> Self {
        Self {
            job_id,
            rows: Vec::new(),
            timeseries: Vec::new(),
            segments: Vec::new(),
        }
    }

    /// One ok row.
    pub fn single(job_id: u64, p: &Params, cells: Vec<Cell>) -> Self {
        let mut o = Self::empty(job_id);
        o.push_ok(p, cells);
        o
    }

    /// Several ok rows at the same parameters.
    pub fn many(job_id: u64, p: &Params, rows: Vec<Vec<Cell>>) -> Self {
        let mut o = Self::empty(job_id);
        for cells in rows {
            o.push_ok(p, cells);
        }
        o
    }

    /// One failure row with null kind cells.
    pub fn failed(
        job_id: u64,
        p: &Params,
        status: &'static str,
        message: String,
        width: usize,
    ) -> Self {
        let mut o = Self::empty(job_id);
        o.push(p, status, message, vec![Cell::Null; width]);
        o
    }

    /// Append an ok row.
    pub fn push_ok(&mut self, p: &Params, cells: Vec<Cell>) {
        self.push(p, "ok", String::new(), cells);
    }

    /// Append a row.
    pub fn push(&mut self, p: &Params, status: &'static str, message: String, cells: Vec<Cell>) {
        self.rows.push(Row {
            params: p.values(),
            status,
            message,
            cells,
        });
    }

    /// True when every row is ok.
    pub fn is_ok(&self) -> bool {
        self.rows.iter().all(|r| r.status == "ok")
    }
}

/// The Arrow schema of the main table of a kind.
pub fn schema(columns: &[Column]) -> SchemaRef {
    let mut fields = vec![Field::new("job_id", ArrowType::UInt64, false)];
    fields.extend(
        PARAM_NAMES
            .iter()
            .map(|n| Field::new(*n, ArrowType::Float64, false)),
    );
    fields.push(Field::new("status", ArrowType::Utf8, false));
    fields.push(Field::new("message", ArrowType::Utf8, false));
    fields.extend(
        columns
            .iter()
            .map(|c| Field::new(c.name, arrow_type(c.ty), true)),
    );
    Arc::new(Schema::new(fields))
}

/// The Arrow schema of the time-series table.
pub fn timeseries_schema() -> SchemaRef {
    let mut fields = vec![Field::new("job_id", ArrowType::UInt64, false)];
    for n in ["tau", "x", "u", "z"] {
        fields.push(Field::new(n, ArrowType::Float64, false));
    }
    Arc::new(Schema::new(fields))
}

fn arrow_type(t: DataType) -> ArrowType {
    match t {
        DataType::F64 => ArrowType::Float64,
        DataType::U32 => ArrowType::UInt32,
        DataType::U64 => ArrowType::UInt64,
        DataType::Bool => ArrowType::Boolean,
        DataType::Str => ArrowType::Utf8,
    }
}

enum Builder {
    F64(Float64Builder),
    U32(UInt32Builder),
    U64(UInt64Builder),
    Bool(BooleanBuilder),
    Str(StringBuilder),
}

impl Builder {
    fn new(t: DataType) -> Self {
        match t {
            DataType::F64 => Builder::F64(Float64Builder::new()),
            DataType::U32 => Builder::U32(UInt32Builder::new()),
            DataType::U64 => Builder::U64(UInt64Builder::new()),
            DataType::Bool => Builder::Bool(BooleanBuilder::new()),
            DataType::Str => Builder::Str(StringBuilder::new()),
        }
    }

    /// Append; a cell of the wrong type is stored as null (a programming error in a kind,
    /// caught by the kinds' tests).
    fn append(&mut self, c: &Cell) {
        match (self, c) {
            (Builder::F64(b), Cell::F64(v)) => b.append_option(*v),
            (Builder::U32(b), Cell::U32(v)) => b.append_option(*v),
            (Builder::U64(b), Cell::U64(v)) => b.append_option(*v),
            (Builder::Bool(b), Cell::Bool(v)) => b.append_option(*v),
            (Builder::Str(b), Cell::Str(v)) => b.append_option(v.as_deref()),
            (Builder::F64(b), _) => b.append_null(),
            (Builder::U32(b), _) => b.append_null(),
            (Builder::U64(b), _) => b.append_null(),
            (Builder::Bool(b), _) => b.append_null(),
            (Builder::Str(b), _) => b.append_null(),
        }
    }

    fn finish(&mut self) -> ArrayRef {
        match self {
            Builder::F64(b) => Arc::new(b.finish()),
            Builder::U32(b) => Arc::new(b.finish()),
            Builder::U64(b) => Arc::new(b.finish()),
            Builder::Bool(b) => Arc::new(b.finish()),
            Builder::Str(b) => Arc::new(b.finish()),
        }
    }
}

/// Accumulates rows column-wise into record batches.
pub struct RowBatcher {
    schema: SchemaRef,
    job_id: UInt64Builder,
    params: Vec<Float64Builder>,
    status: StringBuilder,
    message: StringBuilder,
    cells: Vec<Builder>,
    len: usize,
}

impl RowBatcher {
    /// An empty batcher for a kind's columns.
    pub fn new(columns: &[Column]) -> Self {
        Self {
            schema: schema(columns),
            job_id: UInt64Builder::new(),
            params: (0..11).map(|_| Float64Builder::new()).collect(),
            status: StringBuilder::new(),
            message: StringBuilder::new(),
            cells: columns.iter().map(|c| Builder::new(c.ty)).collect(),
            len: 0,
        }
    }

    /// Rows buffered.
    pub fn len(&self) -> usize {
        self.len
    }

    /// True when nothing is buffered.
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// Buffer one row of job `job_id`.
    pub fn push(&mut self, job_id: u64, r: &Row) {
        self.job_id.append_value(job_id);
        for (b, v) in self.params.iter_mut().zip(r.params) {
            b.append_value(v);
        }
        self.status.append_value(r.status);
        self.message.append_value(&r.message);
        for (k, b) in self.cells.iter_mut().enumerate() {
            b.append(r.cells.get(k).unwrap_or(&Cell::Null));
        }
        self.len += 1;
    }

    /// Take the buffered rows as a batch.
    pub fn finish(&mut self) -> Result<RecordBatch, arrow::error::ArrowError> {
        let mut cols: Vec<ArrayRef> = vec![Arc::new(self.job_id.finish())];
        cols.extend(
            self.params
                .iter_mut()
                .map(|b| Arc::new(b.finish()) as ArrayRef),
        );
        cols.push(Arc::new(self.status.finish()));
        cols.push(Arc::new(self.message.finish()));
        cols.extend(self.cells.iter_mut().map(Builder::finish));
        self.len = 0;
        RecordBatch::try_new(self.schema.clone(), cols)
    }
}

/// Accumulates time-series samples.
pub struct SeriesBatcher {
    job_id: UInt64Builder,
    cols: [Float64Builder; 4],
    len: usize,
}

impl Default for SeriesBatcher {
    fn default() -> Self {
        Self {
            job_id: UInt64Builder::new(),
            cols: std::array::from_fn(|_| Float64Builder::new()),
            len: 0,
        }
    }
}

impl SeriesBatcher {
    /// Samples buffered.
    pub fn len(&self) -> usize {
        self.len
    }

    /// True when nothing is buffered.
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// Buffer one sample.
    pub fn push(&mut self, job_id: u64, s: &[f64; 4]) {
        self.job_id.append_value(job_id);
        for (b, v) in self.cols.iter_mut().zip(s) {
            b.append_value(*v);
        }
        self.len += 1;
    }

    /// Take the buffered samples as a batch.
    pub fn finish(&mut self) -> Result<RecordBatch, arrow::error::ArrowError> {
        let mut cols: Vec<ArrayRef> = vec![Arc::new(self.job_id.finish())];
        cols.extend(
            self.cols
                .iter_mut()
                .map(|b| Arc::new(b.finish()) as ArrayRef),
        );
        self.len = 0;
        RecordBatch::try_new(timeseries_schema(), cols)
    }
}
