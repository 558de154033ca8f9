//! Property test: random valid tables written with core's
//! `recording::stream_csv` read back bit for bit, whatever the line
//! endings, trailing newline and chunking.

use std::path::Path;

use proptest::prelude::*;
use taskframe_core::recording::stream_csv;
use taskframe_core::trial::Stream;
use taskframe_data_recorded::csv::Csv;

fn finite() -> impl Strategy<Value = f64> {
    prop_oneof![
        prop::num::f64::NORMAL,
        prop::num::f64::SUBNORMAL,
        prop::num::f64::ZERO,
        (-1e6f64..1e6),
        (-1000i64..1000).prop_map(|i| i as f64),
    ]
}

fn table() -> impl Strategy<Value = Stream> {
    (1usize..6, 2usize..60).prop_flat_map(|(ncols, nrows)| {
        (
            prop::collection::vec(1e-9f64..10.0, nrows),
            -1e3f64..1e3,
            prop::collection::vec(prop::collection::vec(finite(), nrows), ncols),
        )
            .prop_map(move |(steps, t0, columns)| {
                let mut t = Vec::with_capacity(steps.len());
                let mut acc = t0;
                for s in steps {
                    acc += s;
                    t.push(acc);
                }
                Stream {
                    t,
                    names: (0..ncols).map(|c| format!("c{c}")).collect(),
                    columns,
                }
            })
    })
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(256))]

    #[test]
    fn stream_csv_round_trips_bit_for_bit(
        s in table(),
        crlf in any::<bool>(),
        trailing in any::<bool>(),
        threads in 1usize..4,
        chunk in 1usize..200,
    ) {
        // stream_csv may have rounded t into equal neighbours only if the
        // generated steps were tiny; keep strictly increasing tables.
        prop_assume!(s.t.windows(2).all(|w| w[1] > w[0]));
        let mut text = stream_csv(&s);
        if !trailing {
            text.pop();
        }
        if crlf {
            text = text.replace('\n', "\r\n");
        }
        let csv = Csv::new(text.as_bytes(), Path::new("p.csv")).unwrap();
        prop_assert_eq!(csv.header().len(), s.names.len() + 1);
        let cols: Vec<usize> = (0..csv.header().len()).collect();
        let got = csv.parse_chunked(&cols, threads, chunk).unwrap();
        let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
        prop_assert_eq!(bits(&got[0]), bits(&s.t));
        for (g, w) in got[1..].iter().zip(&s.columns) {
            prop_assert_eq!(bits(g), bits(w));
        }
    }

    #[test]
    fn read_stream_round_trips(s in table()) {
        prop_assume!(s.t.windows(2).all(|w| w[1] > w[0]));
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("s.csv");
        std::fs::write(&p, stream_csv(&s)).unwrap();
        let back = taskframe_data_recorded::read_stream(&p).unwrap();
        prop_assert_eq!(back, s);
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(2000))]

    /// Arbitrary text from CSV-ish characters never panics the parser: it
    /// gives equal-length columns or an error with a line inside the file.
    #[test]
    fn garbage_never_panics(
        text in "[0-9.,eE+\\-\r\n \tna]{0,300}",
        threads in 1usize..4,
        chunk in 1usize..64,
    ) {
        let path = Path::new("g.csv");
        if let Ok(csv) = Csv::new(text.as_bytes(), path) {
            let cols: Vec<usize> = (0..csv.header().len()).collect();
            match csv.parse_chunked(&cols, threads, chunk) {
                Ok(v) => {
                    let n = v.first().map_or(0, Vec::len);
                    prop_assert!(v.iter().all(|c| c.len() == n));
                    prop_assert!(v.iter().flatten().all(|x| x.is_finite()));
                }
                Err(taskframe_core::Error::Data { location, .. }) => {
                    let lines = text.split('\n').count();
                    prop_assert!(location.line.is_some_and(|l| l >= 1 && l <= lines), "{:?}", location);
                }
                Err(e) => prop_assert!(false, "unexpected error kind: {e}"),
            }
        }
    }
}

/// The content of `text` parsed from memory ([`Csv::new`]) and from a file
/// read in blocks ([`Csv::open`]): the same columns bit for bit, or the
/// same error message.
fn memory_and_file_agree(
    text: &[u8],
    threads: usize,
    chunk: usize,
    block: usize,
) -> Result<(), TestCaseError> {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("b.csv");
    std::fs::write(&path, text).unwrap();
    let bits = |r: taskframe_core::Result<Vec<Vec<f64>>>| {
        r.map(|v| {
            v.iter()
                .map(|c| c.iter().map(|x| x.to_bits()).collect::<Vec<_>>())
                .collect::<Vec<_>>()
        })
        .map_err(|e| e.to_string())
    };
    let mem = Csv::new(text, &path).map_err(|e| e.to_string());
    let file = Csv::open(&path, "").map_err(|e| e.to_string());
    match (mem, file) {
        (Ok(m), Ok(f)) => {
            prop_assert_eq!(m.header(), f.header());
            let cols: Vec<usize> = (0..m.header().len()).rev().step_by(2).collect();
            prop_assert_eq!(
                bits(m.parse_chunked(&cols, threads, chunk)),
                bits(f.parse_blocks(&cols, threads, chunk, block))
            );
        }
        (Err(a), Err(b)) => prop_assert_eq!(a, b),
        (a, b) => prop_assert!(false, "memory {:?}, file {:?}", a.is_ok(), b.is_ok()),
    }
    Ok(())
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(300))]

    /// Valid tables: the file path (blocks of 1 to 99 bytes, so that lines
    /// cross blocks and outgrow them, ranges for 1 to 3 threads) gives the
    /// columns of the in-memory path.
    #[test]
    fn blocks_from_a_file_equal_memory(
        s in table(),
        crlf in any::<bool>(),
        tail in prop::sample::select(vec!["", "\n", "\n\n", "\r\n \t\n"]),
        bom in any::<bool>(),
        threads in 1usize..4,
        chunk in 1usize..200,
        block in 1usize..100,
    ) {
        let mut text = stream_csv(&s);
        text.pop();
        text.push_str(tail);
        if crlf {
            text = text.replace('\n', "\r\n");
        }
        if bom {
            text.insert(0, '\u{feff}');
        }
        memory_and_file_agree(text.as_bytes(), threads, chunk, block)?;
    }

    /// Garbage: the same columns or the same error (file, line, column and
    /// what was expected) either way.
    #[test]
    fn blocks_from_a_file_fail_as_memory(
        text in "[0-9.,eE+\\-\r\n \tna]{0,300}",
        threads in 1usize..4,
        chunk in 1usize..64,
        block in 1usize..40,
    ) {
        memory_and_file_agree(text.as_bytes(), threads, chunk, block)?;
    }
}
