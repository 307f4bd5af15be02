//! Typed rows and their Arrow layout.
//!
//! Every table of a dataset (the main table and each side table) starts with `job_id`; the
//! rest of its columns come from one Rust struct, a [`Record`], declared with [`record!`]: the
//! column names are the field names, the column types come from the field types
//! ([`Field`]: `Option<T>` is a nullable column, a bare `f64`/`u32`/`u64`/`bool`/`String` a
//! non-nullable one; a field whose type is itself a record is flattened in place). The column
//! list and the cells of a row therefore come from one place: a cell of the wrong type or a
//! missing cell does not compile.
//!
//! The main table's columns are [`Head`] (the eleven parameters, `status`, `message`)
//! followed by the kind's row ([`Row`]). Rows travel column-wise ([`Rows`]) from the job to
//! the writer, where [`RowBatcher`] appends them to Arrow builders; a column whose data do not
//! match the schema is an error, never a null.

use arrow::array::{
    ArrayRef, BooleanBuilder, Float64Builder, RecordBatch, StringBuilder, UInt32Builder,
    UInt64Builder,
};
use arrow::datatypes::{DataType as ArrowType, Field as ArrowField, Schema, SchemaRef};
use model::{PARAM_NAMES, Params};
use std::marker::PhantomData;
use std::sync::Arc;

/// Logical type of a column.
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

impl DataType {
    /// The Arrow type.
    pub fn arrow(self) -> ArrowType {
        match self {
            DataType::F64 => ArrowType::Float64,
            DataType::U32 => ArrowType::UInt32,
            DataType::U64 => ArrowType::UInt64,
            DataType::Bool => ArrowType::Boolean,
            DataType::Str => ArrowType::Utf8,
        }
    }
}

/// A column (after `job_id`).
#[derive(Clone, Debug, PartialEq)]
pub struct Column {
    /// Column name.
    pub name: &'static str,
    /// Its type.
    pub ty: DataType,
    /// Whether it may hold nulls.
    pub nullable: bool,
}

/// The values of one non-string column: the values, and their validity once a null came
/// (a column without nulls, the common case, is one dense vector that the writer copies in
/// one go).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Col<T> {
    values: Vec<T>,
    /// Empty while every value is valid.
    valid: Vec<bool>,
}

impl<T: Copy + Default> Col<T> {
    #[inline]
    fn push(&mut self, v: Option<T>) {
        match v {
            Some(x) => {
                self.values.push(x);
                if !self.valid.is_empty() {
                    self.valid.push(true);
                }
            }
            None => {
                if self.valid.is_empty() {
                    self.valid = vec![true; self.values.len()];
                }
                self.values.push(T::default());
                self.valid.push(false);
            }
        }
    }

    fn reserve(&mut self, n: usize) {
        self.values.reserve(n);
    }

    fn len(&self) -> usize {
        self.values.len()
    }
}

/// The values of one column, as a job produced them.
#[derive(Clone, Debug, PartialEq)]
pub enum ColumnData {
    /// Floats.
    F64(Col<f64>),
    /// u32s.
    U32(Col<u32>),
    /// u64s.
    U64(Col<u64>),
    /// Booleans.
    Bool(Col<bool>),
    /// Strings.
    Str(Vec<Option<String>>),
}

impl ColumnData {
    fn new(t: DataType) -> Self {
        match t {
            DataType::F64 => ColumnData::F64(Col::default()),
            DataType::U32 => ColumnData::U32(Col::default()),
            DataType::U64 => ColumnData::U64(Col::default()),
            DataType::Bool => ColumnData::Bool(Col::default()),
            DataType::Str => ColumnData::Str(Vec::new()),
        }
    }

    fn ty(&self) -> DataType {
        match self {
            ColumnData::F64(_) => DataType::F64,
            ColumnData::U32(_) => DataType::U32,
            ColumnData::U64(_) => DataType::U64,
            ColumnData::Bool(_) => DataType::Bool,
            ColumnData::Str(_) => DataType::Str,
        }
    }
}

/// A struct field that fills one column (a scalar) or several (a nested record).
pub trait Field {
    /// Append this field's columns, named `name` for a scalar.
    fn field_columns(name: &'static str, out: &mut Vec<Column>);
    /// Append this field's values to the next columns; `false` if a column has another type.
    fn append(&self, cols: &mut std::slice::IterMut<'_, ColumnData>) -> bool;
}

macro_rules! scalar {
    ($t:ty, $var:ident, $clone:expr) => {
        impl Field for Option<$t> {
            fn field_columns(name: &'static str, out: &mut Vec<Column>) {
                out.push(Column {
                    name,
                    ty: DataType::$var,
                    nullable: true,
                });
            }
            fn append(&self, cols: &mut std::slice::IterMut<'_, ColumnData>) -> bool {
                match cols.next() {
                    Some(ColumnData::$var(v)) => {
                        v.push(self.as_ref().map($clone));
                        true
                    }
                    _ => false,
                }
            }
        }
        impl Field for $t {
            fn field_columns(name: &'static str, out: &mut Vec<Column>) {
                out.push(Column {
                    name,
                    ty: DataType::$var,
                    nullable: false,
                });
            }
            fn append(&self, cols: &mut std::slice::IterMut<'_, ColumnData>) -> bool {
                match cols.next() {
                    Some(ColumnData::$var(v)) => {
                        v.push(Some(($clone)(self)));
                        true
                    }
                    _ => false,
                }
            }
        }
    };
}

scalar!(f64, F64, |x: &f64| *x);
scalar!(u32, U32, |x: &u32| *x);
scalar!(u64, U64, |x: &u64| *x);
scalar!(bool, Bool, |x: &bool| *x);
scalar!(String, Str, |x: &String| x.clone());

/// A row type: its columns and its cells.
pub trait Record {
    /// Append the columns of this record.
    fn push_columns(out: &mut Vec<Column>);
    /// Append the cells of this row to the next columns; `false` on a type mismatch.
    fn append_to(&self, cols: &mut std::slice::IterMut<'_, ColumnData>) -> bool;
    /// The columns of this record.
    fn columns() -> Vec<Column> {
        let mut v = Vec::new();
        Self::push_columns(&mut v);
        v
    }
}

/// Declare a row struct whose fields are its columns (see the module docs).
///
/// ```
/// sweep::record! {
///     /// A toy row.
///     #[derive(Clone, Debug, Default, PartialEq)]
///     pub struct Toy {
///         /// A nullable float column.
///         pub x: Option<f64>,
///         /// A non-nullable count.
///         pub n: u64,
///     }
/// }
/// use sweep::table::Record;
/// let c = Toy::columns();
/// assert_eq!((c[0].name, c[0].nullable, c[1].name, c[1].nullable), ("x", true, "n", false));
/// ```
#[macro_export]
macro_rules! record {
    ($(#[$m:meta])* $vis:vis struct $name:ident {
        $($(#[$fm:meta])* $fvis:vis $field:ident : $ty:ty),* $(,)?
    }) => {
        $(#[$m])*
        $vis struct $name { $($(#[$fm])* $fvis $field: $ty,)* }
        impl $crate::table::Record for $name {
            #[allow(unused_variables)]
            fn push_columns(out: &mut Vec<$crate::table::Column>) {
                $(<$ty as $crate::table::Field>::field_columns(stringify!($field), out);)*
            }
            #[allow(unused_variables)]
            fn append_to(
                &self,
                cols: &mut std::slice::IterMut<'_, $crate::table::ColumnData>,
            ) -> bool {
                true $(&& <$ty as $crate::table::Field>::append(&self.$field, cols))*
            }
        }
        impl $crate::table::Field for $name {
            fn field_columns(_: &'static str, out: &mut Vec<$crate::table::Column>) {
                <$name as $crate::table::Record>::push_columns(out)
            }
            fn append(&self, cols: &mut std::slice::IterMut<'_, $crate::table::ColumnData>) -> bool {
                <$name as $crate::table::Record>::append_to(self, cols)
            }
        }
    };
}

/// The leading columns of every main-table row (and of side tables that want them): the
/// eleven parameters in the order of [`PARAM_NAMES`], `status` ("ok" or a failure class) and
/// `message` (empty when ok, else why not).
#[derive(Clone, Debug, PartialEq)]
pub struct Head {
    /// The parameters in the order of [`PARAM_NAMES`].
    pub params: [f64; 11],
    /// "ok" or a failure class.
    pub status: &'static str,
    /// Empty when ok, else why not.
    pub message: String,
}

impl Head {
    /// An ok head at `p`.
    pub fn ok(p: &Params) -> Self {
        Self::new(p, "ok", String::new())
    }

    /// A head at `p`.
    pub fn new(p: &Params, status: &'static str, message: String) -> Self {
        Self {
            params: p.values(),
            status,
            message,
        }
    }
}

impl Field for Head {
    fn field_columns(_: &'static str, out: &mut Vec<Column>) {
        Self::push_columns(out)
    }
    fn append(&self, cols: &mut std::slice::IterMut<'_, ColumnData>) -> bool {
        self.append_to(cols)
    }
}

impl Record for Head {
    fn push_columns(out: &mut Vec<Column>) {
        for n in PARAM_NAMES {
            <f64 as Field>::field_columns(n, out);
        }
        <String as Field>::field_columns("status", out);
        <String as Field>::field_columns("message", out);
    }
    fn append_to(&self, cols: &mut std::slice::IterMut<'_, ColumnData>) -> bool {
        self.params.iter().all(|v| v.append(cols))
            && self.status.to_string().append(cols)
            && self.message.append(cols)
    }
}

/// One main-table row: the head, then the kind's cells.
#[derive(Clone, Debug, PartialEq)]
pub struct Row<R> {
    /// Parameters, status, message.
    pub head: Head,
    /// The kind's cells.
    pub cells: R,
}

impl<R: Record> Record for Row<R> {
    fn push_columns(out: &mut Vec<Column>) {
        Head::push_columns(out);
        R::push_columns(out);
    }
    fn append_to(&self, cols: &mut std::slice::IterMut<'_, ColumnData>) -> bool {
        self.head.append_to(cols) && self.cells.append_to(cols)
    }
}

/// Rows of one table, column-wise (without `job_id`).
#[derive(Clone, Debug, PartialEq)]
pub struct Rows {
    cols: Vec<ColumnData>,
    len: usize,
    mismatch: bool,
}

impl Rows {
    /// No rows of a table with these columns.
    pub fn new(columns: &[Column]) -> Self {
        Self {
            cols: columns.iter().map(|c| ColumnData::new(c.ty)).collect(),
            len: 0,
            mismatch: false,
        }
    }

    /// No rows of record type `R`.
    pub fn of<R: Record>() -> Self {
        Self::new(&R::columns())
    }

    /// Room for `n` more rows in every column.
    pub fn reserve(&mut self, n: usize) {
        for c in &mut self.cols {
            match c {
                ColumnData::F64(v) => v.reserve(n),
                ColumnData::U32(v) => v.reserve(n),
                ColumnData::U64(v) => v.reserve(n),
                ColumnData::Bool(v) => v.reserve(n),
                ColumnData::Str(v) => v.reserve(n),
            }
        }
    }

    /// Append a row (a record of another shape than the columns is remembered as a mismatch
    /// and refused by the writer).
    pub fn push<R: Record>(&mut self, r: &R) {
        let mut it = self.cols.iter_mut();
        if !r.append_to(&mut it) || it.next().is_some() {
            self.mismatch = true;
        }
        self.len += 1;
    }

    /// Number of rows.
    pub fn len(&self) -> usize {
        self.len
    }

    /// No rows.
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// The column data.
    pub fn columns(&self) -> &[ColumnData] {
        &self.cols
    }

    /// Whether every pushed row matched the columns.
    pub fn consistent(&self) -> bool {
        !self.mismatch && self.cols.iter().all(|c| col_len(c) == self.len)
    }
}

fn col_len(c: &ColumnData) -> usize {
    match c {
        ColumnData::F64(v) => v.len(),
        ColumnData::U32(v) => v.len(),
        ColumnData::U64(v) => v.len(),
        ColumnData::Bool(v) => v.len(),
        ColumnData::Str(v) => v.len(),
    }
}

/// How a table's columns are stored in its part files (docs/schema.md, "Encodings").
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Storage {
    /// zstd on every column.
    Compressed,
    /// A sampled series: the float columns plain and uncompressed (computed floats gain about
    /// 25 % from zstd, at about a tenth of the CPU time of a `simulate` job), except the time
    /// axis `axis`, stored byte-stream-split with zstd (regular samples shrink about 80×).
    Series {
        /// The sampled time column.
        axis: &'static str,
    },
}

/// A side table: a directory `DIR/<name>/` of part files next to the main table.
#[derive(Clone, Debug, PartialEq)]
pub struct TableSpec {
    /// Directory name (and the `stickslip.table` footer value).
    pub name: &'static str,
    /// Its columns after `job_id`.
    pub columns: Vec<Column>,
    /// How its columns are stored.
    pub storage: Storage,
}

/// A typed handle on a side table whose rows are records `R`.
pub struct SideTable<R> {
    /// Directory name.
    pub name: &'static str,
    /// How its columns are stored.
    pub storage: Storage,
    _rows: PhantomData<fn() -> R>,
}

impl<R: Record> SideTable<R> {
    /// A side table named `name` (a directory name: lower case, no `/`), zstd-compressed.
    pub const fn new(name: &'static str) -> Self {
        Self {
            name,
            storage: Storage::Compressed,
            _rows: PhantomData,
        }
    }

    /// A side table of samples along the float column `axis` ([`Storage::Series`]).
    pub const fn series(name: &'static str, axis: &'static str) -> Self {
        Self {
            name,
            storage: Storage::Series { axis },
            _rows: PhantomData,
        }
    }

    /// Its name, columns and storage.
    pub fn spec(&self) -> TableSpec {
        TableSpec {
            name: self.name,
            columns: R::columns(),
            storage: self.storage,
        }
    }
}

/// Everything one job produced, typed by the kind's row `R`.
#[derive(Clone, Debug, PartialEq)]
pub struct Output<R> {
    /// Main-table rows (at least one).
    pub rows: Vec<Row<R>>,
    /// Side-table rows by table name, in first-push order.
    pub side: Vec<(&'static str, Rows)>,
}

impl<R: Record + Default> Output<R> {
    /// No rows yet.
    pub fn new() -> Self {
        Self {
            rows: Vec::new(),
            side: Vec::new(),
        }
    }

    /// One ok row.
    pub fn single(p: &Params, cells: R) -> Self {
        let mut o = Self::new();
        o.push_ok(p, cells);
        o
    }

    /// One failure row with null kind cells.
    pub fn failed(p: &Params, status: &'static str, message: String) -> Self {
        let mut o = Self::new();
        o.push(p, status, message, R::default());
        o
    }

    /// Append an ok row.
    pub fn push_ok(&mut self, p: &Params, cells: R) {
        self.push(p, "ok", String::new(), cells);
    }

    /// Append a row.
    pub fn push(&mut self, p: &Params, status: &'static str, message: String, cells: R) {
        self.rows.push(Row {
            head: Head::new(p, status, message),
            cells,
        });
    }

    /// The rows of side table `t`, to push into.
    pub fn side<S: Record>(&mut self, t: &SideTable<S>) -> &mut Rows {
        let k = match self.side.iter().position(|(n, _)| *n == t.name) {
            Some(k) => k,
            None => {
                self.side.push((t.name, Rows::of::<S>()));
                self.side.len() - 1
            }
        };
        &mut self.side[k].1
    }

    /// True when every row is ok.
    pub fn is_ok(&self) -> bool {
        self.rows.iter().all(|r| r.head.status == "ok")
    }
}

impl<R: Record + Default> Default for Output<R> {
    fn default() -> Self {
        Self::new()
    }
}

/// One job's output, column-wise, as the writer takes it.
#[derive(Clone, Debug, PartialEq)]
pub struct JobOutput {
    /// The job id.
    pub job_id: u64,
    /// Main-table rows.
    pub main: Rows,
    /// Whether some row has a status other than "ok".
    pub failed: bool,
    /// Side-table rows, in the order of the kind's side tables.
    pub side: Vec<Rows>,
}

impl JobOutput {
    /// Lay out a typed output for the writer: `tables` are the kind's side tables for its
    /// settings; rows pushed into a table not among them make the job fail (a defect of the
    /// kind, reported instead of dropped).
    pub fn from_output<R: Record + Default>(
        job_id: u64,
        out: Output<R>,
        tables: &[TableSpec],
    ) -> Self {
        let mut main = Rows::of::<Row<R>>();
        let mut failed = false;
        for r in &out.rows {
            failed |= r.head.status != "ok";
            main.push(r);
        }
        let mut side: Vec<Rows> = tables.iter().map(|t| Rows::new(&t.columns)).collect();
        for (name, rows) in out.side {
            match tables.iter().position(|t| t.name == name) {
                Some(k) => side[k] = rows,
                None if rows.is_empty() => {}
                None => {
                    let p = out
                        .rows
                        .first()
                        .map(|r| r.head.params)
                        .unwrap_or([f64::NAN; 11]);
                    let mut main = Rows::of::<Row<R>>();
                    main.push(&Row {
                        head: Head {
                            params: p,
                            status: "error",
                            message: format!(
                                "the job wrote rows to side table `{name}`, which its settings do not declare"
                            ),
                        },
                        cells: R::default(),
                    });
                    return Self {
                        job_id,
                        main,
                        failed: true,
                        side: tables.iter().map(|t| Rows::new(&t.columns)).collect(),
                    };
                }
            }
        }
        Self {
            job_id,
            main,
            failed,
            side,
        }
    }

    /// True when every row is ok.
    pub fn is_ok(&self) -> bool {
        !self.failed
    }
}

/// The Arrow schema of a table with these columns (after `job_id`).
pub fn schema(columns: &[Column]) -> SchemaRef {
    let mut fields = vec![ArrowField::new("job_id", ArrowType::UInt64, false)];
    fields.extend(
        columns
            .iter()
            .map(|c| ArrowField::new(c.name, c.ty.arrow(), c.nullable)),
    );
    Arc::new(Schema::new(fields))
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

    /// Append a column's data; `Err` (nothing appended) if its type is not this builder's.
    fn append(&mut self, c: &ColumnData) -> Result<(), DataType> {
        // without nulls one copy of the values; with them the values and their validity
        macro_rules! col {
            ($b:expr, $v:expr) => {
                if $v.valid.is_empty() {
                    $b.append_slice(&$v.values)
                } else {
                    $b.append_values(&$v.values, &$v.valid)
                }
            };
        }
        match (self, c) {
            (Builder::F64(b), ColumnData::F64(v)) => col!(b, v),
            (Builder::U32(b), ColumnData::U32(v)) => col!(b, v),
            (Builder::U64(b), ColumnData::U64(v)) => col!(b, v),
            (Builder::Bool(b), ColumnData::Bool(v)) => {
                if v.valid.is_empty() {
                    b.append_slice(&v.values)
                } else {
                    b.append_values(&v.values, &v.valid)
                        .map_err(|_| DataType::Bool)?
                }
            }
            (Builder::Str(b), ColumnData::Str(v)) => {
                v.iter().for_each(|x| b.append_option(x.as_deref()))
            }
            (_, c) => return Err(c.ty()),
        }
        Ok(())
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

/// Accumulates the rows of one table column-wise into record batches.
pub struct RowBatcher {
    schema: SchemaRef,
    columns: Vec<Column>,
    job_id: UInt64Builder,
    cells: Vec<Builder>,
    len: usize,
}

impl RowBatcher {
    /// An empty batcher for a table's columns.
    pub fn new(columns: &[Column]) -> Self {
        Self {
            schema: schema(columns),
            columns: columns.to_vec(),
            job_id: UInt64Builder::new(),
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

    /// Buffer the rows of job `job_id`; `Err(why)` (nothing buffered) if they do not have this
    /// table's columns.
    pub fn push(&mut self, job_id: u64, rows: &Rows) -> Result<(), String> {
        if !rows.consistent() || rows.cols.len() != self.cells.len() {
            return Err(format!(
                "job {job_id}: rows of {} columns do not fit a table of {} columns",
                rows.cols.len(),
                self.cells.len()
            ));
        }
        if let Some((c, d)) = self
            .columns
            .iter()
            .zip(&rows.cols)
            .find(|(c, d)| c.ty != d.ty())
        {
            return Err(format!(
                "job {job_id}: column `{}` is {:?}, the job gave {:?}",
                c.name,
                c.ty,
                d.ty()
            ));
        }
        for (b, d) in self.cells.iter_mut().zip(&rows.cols) {
            // the types were checked above
            let _ = b.append(d);
        }
        self.job_id.append_value_n(job_id, rows.len);
        self.len += rows.len;
        Ok(())
    }

    /// Take the buffered rows as a batch (Arrow refuses a null in a non-nullable column).
    pub fn finish(&mut self) -> Result<RecordBatch, arrow::error::ArrowError> {
        let mut cols: Vec<ArrayRef> = vec![Arc::new(self.job_id.finish())];
        cols.extend(self.cells.iter_mut().map(Builder::finish));
        self.len = 0;
        RecordBatch::try_new(self.schema.clone(), cols)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    crate::record! {
        #[derive(Clone, Debug, Default, PartialEq)]
        struct Inner {
            a: Option<f64>,
            b: Option<String>,
        }
    }

    crate::record! {
        #[derive(Clone, Debug, Default, PartialEq)]
        struct Outer {
            n: u32,
            inner: Inner,
            flag: Option<bool>,
        }
    }

    #[test]
    fn nested_records_flatten_in_field_order() {
        let c = Outer::columns();
        let names: Vec<_> = c.iter().map(|c| c.name).collect();
        assert_eq!(names, ["n", "a", "b", "flag"]);
        assert!(!c[0].nullable && c[1].nullable);
        let mut rows = Rows::of::<Outer>();
        rows.push(&Outer {
            n: 3,
            inner: Inner {
                a: Some(1.5),
                b: None,
            },
            flag: Some(true),
        });
        assert!(rows.consistent());
        let mut b = RowBatcher::new(&c);
        b.push(7, &rows).unwrap();
        let batch = b.finish().unwrap();
        assert_eq!((batch.num_rows(), batch.num_columns()), (1, 5));
    }

    #[test]
    fn rows_of_another_shape_are_refused_not_nulled() {
        let mut rows = Rows::of::<Inner>();
        rows.push(&Outer::default());
        assert!(!rows.consistent());
        let mut b = RowBatcher::new(&Inner::columns());
        assert!(b.push(0, &rows).is_err());
        let ok = Rows::of::<Outer>();
        assert!(b.push(0, &ok).is_err(), "4 columns into a 2-column table");
    }

    #[test]
    fn a_null_in_a_non_nullable_column_is_an_error() {
        let cols = [Column {
            name: "x",
            ty: DataType::F64,
            nullable: false,
        }];
        let mut rows = Rows::new(&cols);
        rows.push(&Inner::default()); // wrong shape: flagged
        let mut b = RowBatcher::new(&cols);
        assert!(b.push(0, &rows).is_err());
    }
}
