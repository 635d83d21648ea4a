//! A plain CSV of droplets for instruments without a reader of their own (PDPA, other
//! shadowgraphs): a header naming `x_mm`, `y_mm`, `diameter_um`, `speed_m_s`, `angle_deg`
//! and optionally `weight`, in any order, then one row per droplet; angles from the downward
//! vertical and positive away from the fan centre, weights the droplets' number weights (1
//! when absent). Rows with the same position form a point.
//!
//! Files as spreadsheets and instrument software export them are read: a UTF-8 byte-order
//! mark, `,`, `;` or tab as separator (whichever splits the header into the most names),
//! quoted names and fields, CRLF line ends, spaces around fields, and blank lines (also
//! rows of empty fields, `;;;;`) skipped. With `;` as separator a number may have a decimal
//! comma (`0,25`); with `,` or tab it may not.

use super::error::{MeasurementError, line_error, number, number_as, read};
use super::{MeasuredDroplet, MeasuredPoint};
use csv::{ReaderBuilder, StringRecord, Trim};
use std::path::Path;

/// The columns every row needs, in the order their values are used.
const COLUMNS: [&str; 5] = ["x_mm", "y_mm", "diameter_um", "speed_m_s", "angle_deg"];

/// `;` where the decimal mark is `,` (European locales), tab from instrument software.
const SEPARATORS: [u8; 3] = [b',', b';', b'\t'];

pub fn read_plain_csv(path: &Path) -> Result<(Vec<MeasuredPoint>, [f64; 2]), MeasurementError> {
    // csv skips the byte-order mark that starts Excel's "CSV UTF-8".
    let text = &read(path)?;
    let names = |separator| {
        rows(path, text, separator).next().map_or(0, |row| row.map_or(0, |(_, r)| r.len()))
    };
    // Of equals the first: `,` before `;` before tab.
    let (separator, _) = SEPARATORS
        .into_iter()
        .map(|s| (s, names(s)))
        .fold((b',', 0), |best, s| if s.1 > best.1 { s } else { best });
    let mut rows = rows(path, text, separator);
    let (header_line, header) = rows.next().transpose()?.unwrap_or((1, StringRecord::new()));
    // To csv a quote after a space is text: ` "y_mm"` is read as `"y_mm"`.
    let header: Vec<String> = header.iter().map(|h| h.trim_matches('"').to_string()).collect();
    let (at, weight_at) = columns(path, header_line, &header)?;
    let decimal_comma = separator == b';';
    let mut points: Vec<MeasuredPoint> = Vec::new();
    let mut range = [f64::INFINITY, 0.0f64];
    for row in rows {
        let (n, f) = row?;
        if f.len() != header.len() {
            let mut problem = format!("expected {} fields, got {}", header.len(), f.len());
            if let Some(missing) = header.get(f.len()..) {
                problem += &format!(": no `{}`", missing.join("`, `"));
            }
            return Err(line_error(path, n, problem));
        }
        let value = |k: usize| {
            if decimal_comma {
                number_as(path, n, &f[k], &header[k], &f[k].trim_matches('"').replace(',', "."))
            } else {
                number(path, n, &f[k], &header[k])
            }
        };
        let v: Vec<f64> = at.iter().map(|&k| value(k)).collect::<Result<_, _>>()?;
        let weight = weight_at.map(value).transpose()?.unwrap_or(1.0);
        if v[2] <= 0.0 || v[3] < 0.0 || weight <= 0.0 {
            return Err(line_error(
                path,
                n,
                "needs diameter_um > 0, speed_m_s >= 0 and weight > 0",
            ));
        }
        let position = [1e-3 * v[0], 1e-3 * v[1]];
        let d = 1e-6 * v[2];
        range = [range[0].min(d), range[1].max(d)];
        let droplet = MeasuredDroplet {
            diameter_m: d,
            speed_m_s: v[3],
            angle_rad: v[4].to_radians(),
            weight,
        };
        match points.iter_mut().find(|p| p.position_m == position) {
            Some(p) => p.droplets.push(droplet),
            None => points.push(MeasuredPoint {
                source: path.into(),
                position_m: position,
                droplets: vec![droplet],
                duration: 1.0,
                report: None,
            }),
        }
    }
    if points.is_empty() {
        return Err(MeasurementError::File {
            path: path.into(),
            problem: "holds no droplets".into(),
        });
    }
    points.sort_by(|a, b| {
        a.position_m[1]
            .total_cmp(&b.position_m[1])
            .then(a.position_m[0].total_cmp(&b.position_m[0]))
    });
    Ok((points, [range[0] * 0.999, range[1] * 1.001]))
}

/// Where each of [`COLUMNS`] and the optional `weight` is in the header on `line`.
fn columns(
    path: &Path,
    line: usize,
    header: &[String],
) -> Result<([usize; 5], Option<usize>), MeasurementError> {
    let refuse = |problem: String| {
        line_error(
            path,
            line,
            format!(
                "{problem}: the header must name {} and optionally weight, in any order, \
                 separated by `,`, `;` or tabs",
                COLUMNS.join(", ")
            ),
        )
    };
    match header {
        [] => return Err(refuse("no header".into())),
        [one] => return Err(refuse(format!("no separator in `{one}`"))),
        _ => {}
    }
    for (k, name) in header.iter().enumerate() {
        if !COLUMNS.contains(&name.as_str()) && name != "weight" {
            return Err(refuse(format!("unknown column `{name}`")));
        }
        if header[..k].contains(name) {
            return Err(refuse(format!("`{name}` is named twice")));
        }
    }
    let find = |name: &str| header.iter().position(|h| h == name);
    let mut at = [0; 5];
    for (k, name) in at.iter_mut().zip(COLUMNS) {
        *k = find(name).ok_or_else(|| refuse(format!("no `{name}` column")))?;
    }
    Ok((at, find("weight")))
}

/// The non-blank rows of `text` split at `separator`, trimmed and unquoted, each with its
/// 1-based line. A row of empty fields is a blank line as spreadsheets export it.
fn rows<'a>(
    path: &'a Path,
    text: &'a str,
    separator: u8,
) -> impl Iterator<Item = Result<(usize, StringRecord), MeasurementError>> + 'a {
    let records = ReaderBuilder::new()
        .has_headers(false)
        .flexible(true)
        .trim(Trim::All)
        .delimiter(separator)
        .from_reader(text.as_bytes())
        .into_records();
    let (bytes, mut counted, mut line) = (text.as_bytes(), 0, 1);
    records.filter_map(move |record| {
        let record = match record {
            Ok(r) if r.iter().all(str::is_empty) => return None,
            Ok(r) => r,
            Err(e) => {
                return Some(Err(MeasurementError::File {
                    path: path.into(),
                    problem: e.to_string(),
                }));
            }
        };
        // csv's own line is where the previous record ended (before blank lines, and
        // before the `\n` of a CRLF), so the line is counted here from the record's start.
        let from = record.position().map_or(counted, |p| p.byte() as usize);
        let start = from + bytes[from..].iter().take_while(|b| matches!(b, b'\r' | b'\n')).count();
        line += bytes[counted..start].iter().filter(|&&b| b == b'\n').count();
        counted = start;
        Some(Ok((line, record)))
    })
}
