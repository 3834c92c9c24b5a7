//! Every command transcript in the README and in `docs/*.md` (a fenced block whose first line
//! starts with `$ grasp-opt ` or `$ cargo run --release -- `) is run, and its output must be the
//! one printed there, so the documented outputs stay real.
//!
//! Compared line by line, after these normalisations on both sides:
//! - lines that report time (`time:`, `time in evaluations:`) are dropped, and a number right
//!   before ` s` or ` ms` reads `#`;
//! - a number of more than 10 significant digits (JSON's full precision) is rounded to 10;
//! - in `compare`'s table the last column (time, s) is dropped;
//! - a line `...` in the documented output stands for any number of lines.
//!
//! Output files (`--csv`, `--out`, `--out-dir`) go to a temporary directory, whose path is taken out of the
//! printed output again (`render` prints the files it wrote).

mod common;

use common::cli::grasp_opt;
use std::path::Path;

/// One documented command and the output printed under it.
struct Transcript {
    source: String,
    command: String,
    expected: Vec<String>,
}

/// The transcripts of one Markdown file.
fn transcripts(file: &str) -> Vec<Transcript> {
    let text = std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join(file))
        .expect("markdown file");
    let mut out = Vec::new();
    let mut block: Option<Vec<(usize, &str)>> = None;
    for (number, line) in text.lines().enumerate() {
        if line.starts_with("```") {
            match block.take() {
                Some(lines) => out.extend(split_block(file, &lines)),
                None => block = Some(Vec::new()),
            }
        } else if let Some(lines) = block.as_mut() {
            lines.push((number + 1, line));
        }
    }
    out
}

/// A block's commands, each with the lines up to the next command.
fn split_block(file: &str, lines: &[(usize, &str)]) -> Vec<Transcript> {
    let is_command =
        |l: &str| l.starts_with("$ grasp-opt ") || l.starts_with("$ cargo run --release -- ");
    if !lines.first().is_some_and(|(_, l)| is_command(l)) {
        return Vec::new();
    }
    let mut out: Vec<Transcript> = Vec::new();
    for &(number, line) in lines {
        if is_command(line) {
            out.push(Transcript {
                source: format!("{file}:{number}"),
                command: line.to_string(),
                expected: Vec::new(),
            });
        } else if let Some(t) = out.last_mut() {
            t.expected.push(line.to_string());
        }
    }
    for t in &mut out {
        while t.expected.last().is_some_and(|l| l.trim().is_empty()) {
            t.expected.pop();
        }
    }
    out
}

/// The arguments after the program name, with output files sent to `dir`.
fn arguments(command: &str, dir: &Path) -> Vec<String> {
    let rest = command
        .strip_prefix("$ grasp-opt ")
        .or_else(|| command.strip_prefix("$ cargo run --release -- "))
        .expect("a command line");
    let mut args: Vec<String> = rest.split_whitespace().map(str::to_string).collect();
    for i in 1..args.len() {
        if ["--csv", "--out", "--out-dir"].contains(&args[i - 1].as_str()) {
            args[i] = dir.join(&args[i]).display().to_string();
        }
    }
    args
}

/// `line` with every number right before ` s` or ` ms` (at a word's end) written `#`, and every
/// number of more than 10 significant digits (JSON's full precision) rounded to 10.
fn normalised_numbers(line: &str) -> String {
    let chars: Vec<char> = line.chars().collect();
    let mut out = String::new();
    let mut i = 0;
    while i < chars.len() {
        let start = i;
        while i < chars.len() && (chars[i].is_ascii_digit() || chars[i] == '.') {
            i += 1;
        }
        if i == start {
            out.push(chars[i]);
            i += 1;
            continue;
        }
        let number: String = chars[start..i].iter().collect();
        let duration = [" s", " ms"].into_iter().any(|unit| {
            let unit: Vec<char> = unit.chars().collect();
            let end = i + unit.len();
            chars.get(i..end) == Some(&unit[..])
                && chars.get(end).is_none_or(|c| !c.is_alphanumeric())
        });
        let digits = number.trim_start_matches(['0', '.']).chars().filter(char::is_ascii_digit);
        match number.parse::<f64>() {
            _ if duration && number.contains('.') => out.push('#'),
            Ok(x) if digits.count() > 10 => out.push_str(&format!("{x:.9e}")),
            _ => out.push_str(&number),
        }
    }
    out
}

/// The lines compared: time lines dropped, durations and `compare`'s time column blanked.
fn normalised(lines: &[String]) -> Vec<String> {
    let mut table = false;
    lines
        .iter()
        .filter(|l| {
            let t = l.trim_start();
            !(t.starts_with("time:") || t.starts_with("time in evaluations:"))
        })
        .map(|l| {
            if l.starts_with("hand ") && l.trim_end().ends_with("time s") {
                table = true;
            } else if !l.contains('%') {
                table = false;
            }
            let l = if table {
                l.trim_end().rsplit_once(char::is_whitespace).map_or(l.as_str(), |(a, _)| a)
            } else {
                l.as_str()
            };
            normalised_numbers(l.trim_end())
        })
        .collect()
}

/// Where `expected` (with `...` elisions) does not match `actual`, if anywhere.
fn mismatch(expected: &[String], actual: &[String]) -> Option<String> {
    let mut at = 0;
    let mut first = true;
    for chunk in expected.split(|l| l.trim() == "...") {
        let found = if first {
            actual.get(..chunk.len()).filter(|a| *a == chunk).map(|_| 0)
        } else {
            (at..=actual.len().saturating_sub(chunk.len()))
                .find(|&i| actual.get(i..i + chunk.len()) == Some(chunk))
        };
        match found {
            Some(i) => at = i + chunk.len(),
            None => {
                let line = chunk.first().map_or("(end)", |l| l.as_str());
                return Some(format!("no match for the documented lines from {line:?}"));
            }
        }
        first = false;
    }
    let last_is_elision = expected.last().is_some_and(|l| l.trim() == "...");
    (at != actual.len() && !last_is_elision)
        .then(|| format!("extra output from line {}: {:?}", at + 1, actual[at]))
}

#[test]
fn documented_outputs_are_what_the_commands_print() {
    let mut files = vec!["README.md".to_string()];
    let docs = Path::new(env!("CARGO_MANIFEST_DIR")).join("docs");
    let mut pages: Vec<String> = std::fs::read_dir(docs)
        .expect("docs/")
        .map(|e| e.expect("entry").file_name().to_string_lossy().into_owned())
        .filter(|name| name.ends_with(".md"))
        .map(|name| format!("docs/{name}"))
        .collect();
    pages.sort();
    files.extend(pages);

    let dir = tempfile::tempdir().expect("temp dir");
    let mut failures = Vec::new();
    let mut checked = 0;
    for file in &files {
        for t in transcripts(file) {
            let args = arguments(&t.command, dir.path());
            let out = grasp_opt(&args.iter().map(String::as_str).collect::<Vec<_>>());
            let printed = String::from_utf8_lossy(&out.stdout)
                .replace(&format!("{}/", dir.path().display()), "");
            let actual: Vec<String> = printed.lines().map(str::to_string).collect();
            let problem = if !out.status.success() {
                Some(format!(
                    "exit {:?}: {}",
                    out.status.code(),
                    String::from_utf8_lossy(&out.stderr)
                ))
            } else {
                mismatch(&normalised(&t.expected), &normalised(&actual))
            };
            if let Some(p) = problem {
                failures
                    .push(format!("{} `{}`: {p}\n--- printed:\n{printed}", t.source, t.command));
            }
            checked += 1;
        }
    }
    assert!(checked >= 10, "only {checked} transcripts found");
    assert!(
        failures.is_empty(),
        "{} of {checked} transcripts differ:\n{}",
        failures.len(),
        failures.join("\n")
    );
}

#[test]
fn durations_and_elisions_are_normalised() {
    let lines = |v: &[&str]| v.iter().map(|s| s.to_string()).collect::<Vec<_>>();
    assert_eq!(
        normalised_numbers("105 evaluations, 3225 clearance queries, 0.20 s"),
        "105 evaluations, 3225 clearance queries, # s"
    );
    assert_eq!(normalised_numbers("6 seeds; wall time 0.45 s"), "6 seeds; wall time # s");
    assert_eq!(normalised_numbers("locate 0.25 ms (94 queries)"), "locate # ms (94 queries)");
    assert_eq!(normalised_numbers("1.5 steps, 12 s"), "1.5 steps, 12 s");
    assert_eq!(
        normalised_numbers("  -0.05411366337844821,"),
        normalised_numbers("  -0.05411366337844817,")
    );
    assert_ne!(normalised_numbers("0.0541136633"), normalised_numbers("0.0541136634"));
    let table = lines(&[
        "hand                     best ε  median ε   best v  closure evaluations   time s",
        "Barrett BH8              0.3702    0.3051   2.6688     100%        1258     0.22",
        "6 seeds per hand",
    ]);
    assert_eq!(
        normalised(&table)[1],
        "Barrett BH8              0.3702    0.3051   2.6688     100%        1258"
    );
    let actual = lines(&["a", "b", "c", "d"]);
    assert_eq!(mismatch(&lines(&["a", "...", "d"]), &actual), None);
    assert_eq!(mismatch(&lines(&["a", "b", "c", "d"]), &actual), None);
    assert!(mismatch(&lines(&["a", "c"]), &actual).is_some());
    assert!(mismatch(&lines(&["a", "...", "c"]), &actual).is_some());
    assert!(mismatch(&lines(&["b", "...", "d"]), &actual).is_some());
}
