//! The Parquet files: a streaming writer ([`FrameWriter`]) that plain-encodes every column,
//! whole-frame writes, lazy scans, the join of part files into one table ([`concat`]) and
//! row counts. Every file carries the caller's provenance (tool version, campaign, seed, ...)
//! in its key-value metadata.

use super::schema::{case_frame, case_schema};
use crate::campaign::case::CaseRow;
use crate::campaign::error::{io_at, polars_at, TableError};
use crate::campaign::layout::write_atomic;
use polars::prelude::*;
use polars_parquet::write::{
    get_dtype_encoding, row_group_iter, schema_to_metadata_key, to_parquet_schema,
    CompressionOptions, Encoding, FileWriter, KeyValue, ParquetType,
    StatisticsOptions as ParquetStatistics, Version, WriteOptions,
};
use std::fs::File;
use std::io::BufWriter;
use std::path::{Path, PathBuf};

/// Rows read at a time when parts are joined: bounds the memory of [`concat`].
pub const CONCAT_SLICE_ROWS: usize = 16_384;

/// The `ARROW:schema` entry of a file of `schema`, with strings as Arrow's `large_string`.
/// Left to itself the polars writer declares its own `string_view`, which pyarrow reads but
/// cannot compare or sort (`pc.equal(t["status"], "ok")` has no kernel for it). The hint only
/// says which Arrow type readers build from the Parquet strings, which are the same either way.
fn arrow_schema_hint(schema: &Schema) -> KeyValue {
    schema_to_metadata_key(&schema.to_arrow(CompatLevel::oldest()))
}

/// What a Parquet file is for, which decides how it is written.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FileRole {
    /// A table users read: LZ4 (a third of zstd's cost on the float columns, which hardly
    /// compress) and column statistics (min, max, null count) for readers that skip row groups.
    Table,
    /// A part file, which only the join into the final tables reads, whole: neither
    /// compression nor statistics (their min/max scan was the writer thread's largest cost).
    Part,
}

/// Rows per row group of [`write_parquet`] (polars' default).
const ROW_GROUP_ROWS: usize = 512 * 512;

/// Writes `df` to a new Parquet file with `metadata` as its key-value metadata, as `role` asks,
/// in row groups of [`ROW_GROUP_ROWS`].
pub fn write_parquet(
    df: &DataFrame,
    path: &Path,
    metadata: &[(String, String)],
    role: FileRole,
) -> Result<(), TableError> {
    let mut writer = FrameWriter::create(path, df.schema(), metadata, role)?;
    let mut offset = 0;
    while offset < df.height() {
        let mut group = df.slice(offset as i64, ROW_GROUP_ROWS);
        group.rechunk_mut();
        writer.write(&group)?;
        offset += ROW_GROUP_ROWS;
    }
    writer.finish()?;
    Ok(())
}

/// Streams frames of one schema to a Parquet file, one row group per [`write`](Self::write),
/// through polars-parquet's file writer with every column plain-encoded: polars' own writer
/// tries a dictionary on every column and first estimates each one's distinct values over all
/// its rows (a HyperLogLog pass), which for the float columns of the tables is a quarter of
/// a campaign's writing and ends in the plain encoding anyway.
pub struct FrameWriter {
    path: PathBuf,
    writer: FileWriter<BufWriter<File>>,
    fields: Vec<ParquetType>,
    encodings: Vec<Vec<Encoding>>,
    options: WriteOptions,
    key_values: Vec<KeyValue>,
    rows: u64,
}

impl FrameWriter {
    /// Creates (or truncates) `path`; `metadata` goes into the file's key-value metadata.
    pub fn create(
        path: &Path,
        schema: &Schema,
        metadata: &[(String, String)],
        role: FileRole,
    ) -> Result<Self, TableError> {
        let file = File::create(path).map_err(io_at(path))?;
        let (statistics, compression) = match role {
            FileRole::Table => (ParquetStatistics::default(), CompressionOptions::Lz4Raw),
            FileRole::Part => (ParquetStatistics::empty(), CompressionOptions::Uncompressed),
        };
        let options = WriteOptions {
            statistics,
            compression,
            version: Version::V1,
            data_page_size: None,
        };
        let arrow = schema.to_arrow(CompatLevel::newest());
        let fields = to_parquet_schema(&arrow)
            .map_err(polars_at(path))?
            .fields()
            .to_vec();
        let encodings = arrow
            .iter_values()
            .map(|f| vec![Encoding::Plain; get_dtype_encoding(&f.dtype).len()])
            .collect();
        let writer =
            FileWriter::try_new(BufWriter::new(file), arrow, options).map_err(polars_at(path))?;
        let mut key_values = vec![arrow_schema_hint(schema)];
        key_values.extend(metadata.iter().map(|(key, value)| KeyValue {
            key: key.clone(),
            value: Some(value.clone()),
        }));
        Ok(FrameWriter {
            path: path.to_path_buf(),
            writer,
            fields,
            encodings,
            options,
            key_values,
            rows: 0,
        })
    }

    /// Appends `df` as one row group per chunk (nothing for an empty frame); its columns'
    /// chunks must be aligned (one chunk each after `rechunk_mut`).
    pub fn write(&mut self, df: &DataFrame) -> Result<(), TableError> {
        for batch in df.iter_chunks(CompatLevel::newest(), false) {
            let rows = batch.len() as u64;
            if rows == 0 {
                continue;
            }
            let encodings = self.encodings.iter().cloned().collect();
            let group = row_group_iter(batch, encodings, self.fields.clone(), self.options);
            self.writer
                .write(rows, group)
                .map_err(polars_at(&self.path))?;
            self.rows += rows;
        }
        Ok(())
    }

    /// Writes the footer and flushes the file; returns the number of rows written.
    pub fn finish(mut self) -> Result<u64, TableError> {
        self.writer
            .end(Some(self.key_values))
            .map_err(polars_at(&self.path))?;
        // The buffer's last bytes reach the file here, where a full disk is an error.
        self.writer
            .into_inner()
            .into_inner()
            .map_err(|e| io_at(&self.path)(e.into_error()))?;
        Ok(self.rows)
    }
}

/// Streams case rows to `cases.parquet`, one row group per [`write`](Self::write) call, so
/// memory does not grow with the number of cases.
pub struct CaseTableWriter {
    frames: FrameWriter,
    input_names: Vec<String>,
    chained: bool,
}

impl CaseTableWriter {
    /// Creates (or truncates) `path`; `metadata` goes into the file's key-value metadata.
    pub fn create(
        path: &Path,
        input_names: &[String],
        chained: bool,
        metadata: &[(String, String)],
    ) -> Result<Self, TableError> {
        let schema = case_schema(input_names, chained).map_err(polars_at(path))?;
        Ok(CaseTableWriter {
            frames: FrameWriter::create(path, &schema, metadata, FileRole::Table)?,
            input_names: input_names.to_vec(),
            chained,
        })
    }

    /// Appends `rows` as one row group (nothing for an empty slice).
    pub fn write(&mut self, rows: &[CaseRow]) -> Result<(), TableError> {
        let df = case_frame(rows, &self.input_names, self.chained)
            .map_err(polars_at(&self.frames.path))?;
        self.frames.write(&df)
    }

    /// Writes the footer; returns the number of rows written.
    pub fn finish(self) -> Result<u64, TableError> {
        self.frames.finish()
    }
}

/// A lazy scan of `path` (a glob when `glob`), with its schema, which reading the footer
/// checks.
pub(crate) fn scan(path: &Path, glob: bool) -> Result<(LazyFrame, SchemaRef), TableError> {
    let args = ScanArgsParquet {
        glob,
        ..Default::default()
    };
    let mut lf = LazyFrame::scan_parquet(PlRefPath::new(path.to_string_lossy()), args)
        .map_err(polars_at(path))?;
    let schema = lf.collect_schema().map_err(polars_at(path))?;
    Ok((lf, schema))
}

/// [`scan`] of the Parquet files `paths` (at least one) as one table; errors name `dir`.
pub(crate) fn scan_files(
    dir: &Path,
    paths: &[PathBuf],
) -> Result<(LazyFrame, SchemaRef), TableError> {
    let paths: Vec<PlRefPath> = paths
        .iter()
        .map(|p| PlRefPath::new(p.to_string_lossy()))
        .collect();
    let mut lf = LazyFrame::scan_parquet_files(paths.into(), ScanArgsParquet::default())
        .map_err(polars_at(dir))?;
    let schema = lf.collect_schema().map_err(polars_at(dir))?;
    Ok((lf, schema))
}

/// Rows in the footer of a Parquet file.
pub fn parquet_rows(path: &Path) -> Result<u64, TableError> {
    let file = File::open(path).map_err(io_at(path))?;
    let rows = ParquetReader::new(file)
        .num_rows()
        .map_err(polars_at(path))?;
    Ok(rows as u64)
}

/// Streams the Parquet files `inputs`, in order, into one file at `output` with `schema`
/// (written atomically, [`write_atomic`]); returns the rows written. The output
/// has row groups of exactly [`CONCAT_SLICE_ROWS`] rows (the last one fewer), whatever the
/// inputs, so the same rows give the same file, and the same summary statistics to the last
/// bit, however the parts or shards fell; memory holds at most two such groups.
pub fn concat(
    inputs: &[PathBuf],
    output: &Path,
    schema: &Schema,
    metadata: &[(String, String)],
) -> Result<u64, TableError> {
    let write = |tmp: &Path| -> Result<u64, TableError> {
        let mut writer = FrameWriter::create(tmp, schema, metadata, FileRole::Table)?;
        let mut pending: Option<DataFrame> = None;
        for input in inputs {
            let total = parquet_rows(input)? as usize;
            let mut offset = 0;
            while offset < total {
                let file = File::open(input).map_err(io_at(input))?;
                let df = ParquetReader::new(file)
                    .with_slice(Some((offset, CONCAT_SLICE_ROWS)))
                    .finish()
                    .map_err(polars_at(input))?;
                offset += df.height().max(1);
                let mut all = match pending.take() {
                    Some(mut p) => {
                        p.vstack_mut(&df).map_err(polars_at(input))?;
                        p
                    }
                    None => df,
                };
                while all.height() >= CONCAT_SLICE_ROWS {
                    let rest = all.slice(CONCAT_SLICE_ROWS as i64, usize::MAX);
                    write_group(all.slice(0, CONCAT_SLICE_ROWS), &mut writer)?;
                    all = rest;
                }
                pending = Some(all);
            }
        }
        if let Some(rest) = pending {
            write_group(rest, &mut writer)?;
        }
        writer.finish()
    };
    write_atomic(output, write, |e| io_at(output)(e))
}

/// Writes `df` as one row group.
fn write_group(mut df: DataFrame, writer: &mut FrameWriter) -> Result<(), TableError> {
    df.rechunk_mut();
    writer.write(&df)
}

/// The value of `key` in the key-value metadata of the Parquet file `path` (where tethermc
/// writes its provenance), if the file has one.
pub fn parquet_metadata_value(path: &Path, key: &str) -> Option<String> {
    let mut reader = ParquetReader::new(File::open(path).ok()?);
    let metadata = reader.get_metadata().ok()?;
    let kv = metadata.key_value_metadata().as_ref()?;
    kv.iter().find(|e| e.key == key)?.value.clone()
}
