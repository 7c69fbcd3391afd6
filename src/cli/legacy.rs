//! BBM's argument style, translated into ordinary flags before clap parses the command line.
//!
//! BBM's tools take `key=value` words (`bsdfmodel=GGX() filename=a.pfm light=[0,0,1]`) and
//! bare words for booleans (`maskZero`). The translation is generic, driven by clap's own
//! description of the command ([`clap::Command`] introspection), so options added to any tool
//! work in both styles without further code:
//!
//! - `key=value` where `key` names an option of the current (sub)command becomes
//!   `--long=value`. A key matches an option's long name, one of its aliases (e.g. the alias
//!   `bsdfmodel` of `--bsdf`, `filename` of `--output`) or its id, exactly or ignoring case,
//!   `-` and `_` (so `maskZero` matches `--mask-zero`, `importanceSampling` matches
//!   `--importance-sampling`). A key naming a positional argument gives its value in place
//!   (`test=pdf` for a positional `test`); `key=value` whose value names a subcommand of the
//!   current command selects that subcommand (wherever it appears).
//! - A bare word naming a boolean flag becomes that flag (`maskZero` → `--mask-zero`);
//!   `flag=true|false|1|0|yes|no|on|off` sets or leaves it.
//! - Words starting with `-` and the values of options that take one are passed through
//!   untouched; everything after `--` too.
//! - A `key=value` whose key names nothing is an error naming every such key.
//!
//! The program name selects a tool: run as `renderSphere`, `plotBsdf` or `checkBsdf` (a link
//! made by `bbm install-links`) the binary is `bbm render-sphere`, `bbm plot`, `bbm check`.

use crate::error::{Error, Result};
use clap::{Arg, ArgAction, Command};
use std::collections::VecDeque;
use std::ffi::OsString;

/// BBM's tool names and the subcommands they run.
pub const LEGACY_TOOLS: &[(&str, &str)] = &[
    ("renderSphere", "render-sphere"),
    ("plotBsdf", "plot"),
    ("checkBsdf", "check"),
];

/// The subcommand a program name selects, if it is one of BBM's tool names.
pub fn tool_for_program(argv0: &std::ffi::OsStr) -> Option<&'static str> {
    let stem = std::path::Path::new(argv0).file_stem()?.to_str()?;
    LEGACY_TOOLS
        .iter()
        .find(|(name, _)| *name == stem)
        .map(|(_, sub)| *sub)
}

fn normalize(s: &str) -> String {
    s.chars()
        .filter(|c| *c != '-' && *c != '_')
        .flat_map(char::to_lowercase)
        .collect()
}

fn is_key(s: &str) -> bool {
    let mut c = s.chars();
    c.next()
        .is_some_and(|c| c.is_ascii_alphabetic() || c == '_')
        && c.all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-')
}

/// `key=value` with `key` an identifier.
fn split_key_value(s: &str) -> Option<(&str, &str)> {
    let (k, v) = s.split_once('=')?;
    is_key(k).then_some((k, v))
}

fn names_of(arg: &Arg) -> Vec<String> {
    let mut n = vec![arg.get_id().as_str().to_string()];
    if let Some(l) = arg.get_long() {
        n.push(l.to_string());
    }
    if let Some(a) = arg.get_all_aliases() {
        n.extend(a.into_iter().map(str::to_string));
    }
    n
}

/// The argument of `cmd` a keyword names (exactly, else ignoring case, `-` and `_`).
pub fn find_keyword<'a>(cmd: &'a Command, key: &str) -> Option<&'a Arg> {
    let args: Vec<&Arg> = cmd
        .get_arguments()
        .filter(|a| a.get_id() != "help" && a.get_id() != "version")
        .collect();
    if let Some(a) = args.iter().find(|a| names_of(a).iter().any(|n| n == key)) {
        return Some(a);
    }
    let k = normalize(key);
    args.into_iter()
        .find(|a| names_of(a).iter().any(|n| normalize(n) == k))
}

fn find_subcommand<'a>(cmd: &'a Command, name: &str) -> Option<&'a Command> {
    cmd.get_subcommands()
        .find(|s| s.get_name() == name || s.get_all_aliases().any(|a| a == name))
}

fn takes_value(arg: &Arg) -> bool {
    arg.get_action().takes_values()
}

/// A switch: a flag without value, or an option whose value is optional
/// (`num_args = 0..=1`, e.g. `--sample-sphere [BOOL]`).
fn is_flag(arg: &Arg) -> bool {
    !arg.is_positional()
        && (matches!(arg.get_action(), ArgAction::SetTrue | ArgAction::Count)
            || optional_value(arg))
}

fn optional_value(arg: &Arg) -> bool {
    takes_value(arg) && arg.get_num_args().is_some_and(|r| r.min_values() == 0)
}

/// An option that consumes the next word as its value.
fn needs_value(arg: &Arg) -> bool {
    takes_value(arg) && !optional_value(arg)
}

/// How the option is spelled on the command line, for messages: `--long` or `-s`.
fn spelling(arg: &Arg) -> String {
    match (arg.get_long(), arg.get_short()) {
        (Some(l), _) => format!("--{l}"),
        (None, Some(s)) => format!("-{s}"),
        _ => arg.get_id().to_string(),
    }
}

/// BBM's name of an option: its first alias, else its long name in camelCase.
fn bbm_name(arg: &Arg) -> String {
    if let Some(a) = arg.get_all_aliases().and_then(|a| a.first().copied()) {
        return a.to_string();
    }
    let base = arg
        .get_long()
        .unwrap_or_else(|| arg.get_id().as_str())
        .to_string();
    let mut out = String::new();
    let mut up = false;
    for c in base.chars() {
        if c == '-' || c == '_' {
            up = true;
        } else if up {
            out.extend(c.to_uppercase());
            up = false;
        } else {
            out.push(c);
        }
    }
    out
}

fn parse_bool(s: &str) -> Option<bool> {
    match s.to_ascii_lowercase().as_str() {
        "" | "true" | "1" | "yes" | "on" => Some(true),
        "false" | "0" | "no" | "off" => Some(false),
        _ => None,
    }
}

/// If `cmd` has subcommands and none is named by a bare word, pick one from a `key=value`
/// word whose value names a subcommand (BBM's `test=pdf`) and move it to the front.
fn select_subcommand(cmd: &Command, toks: &mut VecDeque<OsString>) {
    if !cmd.has_subcommands() {
        return;
    }
    let mut skip_next = false;
    let mut candidate = None;
    for (i, t) in toks.iter().enumerate() {
        let Some(s) = t.to_str() else { continue };
        if std::mem::take(&mut skip_next) {
            continue;
        }
        if s == "--" {
            break;
        }
        if s.starts_with('-') {
            skip_next = option_needs_next(cmd, s);
            continue;
        }
        if find_subcommand(cmd, s).is_some() {
            return;
        }
        if let Some((k, v)) = split_key_value(s) {
            if candidate.is_none()
                && find_keyword(cmd, k).is_none()
                && find_subcommand(cmd, v).is_some()
            {
                candidate = Some((i, v.to_string()));
            }
        }
    }
    if let Some((i, v)) = candidate {
        toks.remove(i);
        toks.push_front(v.into());
    }
}

/// Whether an option word (starting with `-`) is followed by its value as a separate word.
fn option_needs_next(cmd: &Command, s: &str) -> bool {
    if let Some(long) = s.strip_prefix("--") {
        if long.contains('=') || long.is_empty() {
            return false;
        }
        return cmd
            .get_arguments()
            .find(|a| {
                a.get_long() == Some(long) || a.get_all_aliases().is_some_and(|v| v.contains(&long))
            })
            .is_some_and(needs_value);
    }
    let mut chars = s.chars().skip(1);
    match (chars.next(), chars.next()) {
        (Some(c), None) => cmd
            .get_arguments()
            .find(|a| a.get_short() == Some(c))
            .is_some_and(needs_value),
        _ => false,
    }
}

/// The output's program name and the words to translate: run under one of BBM's tool
/// names, the program is `bbm` and the words start with that tool's subcommand.
fn program_and_words(argv: Vec<OsString>) -> (Vec<OsString>, VecDeque<OsString>) {
    let mut it = argv.into_iter();
    let prog = it.next().unwrap_or_else(|| OsString::from("bbm"));
    let mut toks: VecDeque<OsString> = it.collect();
    let mut out = Vec::with_capacity(toks.len() + 2);
    match tool_for_program(&prog) {
        Some(sub) => {
            out.push(OsString::from("bbm"));
            toks.push_front(sub.into());
        }
        None => out.push(prog),
    }
    (out, toks)
}

/// The clap words of `key=value` for an argument of `cmd` (None: the key names nothing).
fn keyword_words(
    cmd: &Command,
    key: &str,
    value: &str,
    word: &str,
) -> Result<Option<Vec<OsString>>> {
    Ok(Some(match find_keyword(cmd, key) {
        Some(arg) if arg.is_positional() => vec![value.into()],
        Some(arg) if takes_value(arg) => match arg.get_long() {
            Some(l) => vec![format!("--{l}={value}").into()],
            None => vec![spelling(arg).into(), value.into()],
        },
        Some(arg) if is_flag(arg) => match parse_bool(value) {
            Some(true) => vec![spelling(arg).into()],
            Some(false) => vec![],
            None => {
                let (key, s) = (crate::text::quote(key), crate::text::quote(word));
                return Err(Error::Usage(format!(
                    "`{key}` is a switch: expected `{key}`, `{key}=true` or `{key}=false`, got `{s}`"
                )));
            }
        },
        _ => return Ok(None),
    }))
}

/// The error for keywords that name nothing, with every keyword `cmd` takes.
fn unknown_keywords(cmd: &Command, path: &[String], unknown: &[String]) -> Error {
    let known: Vec<String> = cmd
        .get_arguments()
        .filter(|a| a.get_id() != "help" && a.get_id() != "version" && !a.is_hide_set())
        .map(bbm_name)
        .collect();
    let list: Vec<String> = unknown
        .iter()
        .map(|k| format!("`{}`", crate::text::quote(k)))
        .collect();
    Error::Usage(format!(
        "invalid keyword{} {} for `{}` (valid keywords: {})",
        if unknown.len() > 1 { "s" } else { "" },
        list.join(", "),
        path.join(" "),
        known.join(", ")
    ))
}

/// A `key=value` word that is not UTF-8 and whose key names an argument of `cmd` (BBM's
/// `filename=` with a non-UTF-8 name): say so, rather than leave clap to call the whole word
/// an unexpected argument. bbm's file names are UTF-8 (they are echoed in messages and in
/// fit-file and report text).
fn refuse_non_utf8_keyword(cmd: &Command, word: &std::ffi::OsStr) -> Result<()> {
    let lossy = word.to_string_lossy();
    match split_key_value(&lossy) {
        Some((key, value)) if find_keyword(cmd, key).is_some() => Err(Error::Usage(format!(
            "the value of `{key}=` is not valid UTF-8 (`{}`, with U+FFFD for its invalid bytes); bbm takes UTF-8 names: rename the file or choose another name",
            crate::text::quote(value)
        ))),
        _ => Ok(()),
    }
}

/// Translate argv (program name first) into ordinary clap arguments for `cmd` (which is
/// built here, so that global options are visible on every subcommand).
pub fn translate(cmd: &mut Command, argv: Vec<OsString>) -> Result<Vec<OsString>> {
    cmd.build();
    let (mut out, mut toks) = program_and_words(argv);
    let mut cur: &Command = cmd;
    let mut path = vec![cur.get_name().to_string()];
    let mut unknown: Vec<String> = Vec::new();
    select_subcommand(cur, &mut toks);
    while let Some(t) = toks.pop_front() {
        let Some(s) = t.to_str().map(str::to_string) else {
            refuse_non_utf8_keyword(cur, &t)?;
            out.push(t);
            continue;
        };
        if s == "--" {
            out.push(t);
            out.extend(toks.drain(..));
            break;
        }
        if s.starts_with('-') && s.len() > 1 {
            let needs = option_needs_next(cur, &s);
            out.push(t);
            if needs {
                out.extend(toks.pop_front());
            }
            continue;
        }
        if let Some((key, value)) = split_key_value(&s) {
            match keyword_words(cur, key, value, &s)? {
                Some(words) => out.extend(words),
                None => unknown.push(key.to_string()),
            }
            continue;
        }
        if is_key(&s) {
            if let Some(sub) = find_subcommand(cur, &s) {
                out.push(t);
                cur = sub;
                path.push(cur.get_name().to_string());
                select_subcommand(cur, &mut toks);
                continue;
            }
            if let Some(arg) = find_keyword(cur, &s).filter(|a| is_flag(a)) {
                out.push(spelling(arg).into());
                continue;
            }
        }
        if cur.has_subcommands() && !cur.get_arguments().any(Arg::is_positional) {
            // Not a subcommand of a command that needs one: leave the rest to clap, which
            // reports the unknown subcommand (with suggestions).
            out.push(t);
            out.extend(toks.drain(..));
            break;
        }
        out.push(t);
    }
    if !unknown.is_empty() {
        return Err(unknown_keywords(cur, &path, &unknown));
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use clap::{Args, Parser, Subcommand};

    #[derive(Parser, Debug)]
    #[command(name = "t")]
    struct T {
        #[arg(long, global = true)]
        seed: Option<u64>,
        #[command(subcommand)]
        cmd: Sub,
    }
    #[derive(Subcommand, Debug)]
    enum Sub {
        #[command(alias = "doIt")]
        Do(DoArgs),
        Nest(NestArgs),
    }
    #[derive(Args, Debug)]
    struct DoArgs {
        #[arg(long, num_args = 0..=1, default_missing_value = "true",
              value_parser = clap::builder::BoolishValueParser::new())]
        sample_sphere: Option<bool>,
        #[arg(long = "bsdf", alias = "bsdfmodel")]
        bsdf: Option<String>,
        #[arg(short = 'o', long = "output", alias = "filename")]
        output: Option<String>,
        #[arg(long)]
        mask_zero: bool,
        #[arg(long)]
        importance_sampling: bool,
        #[arg(long)]
        light: Option<String>,
        name: Option<String>,
    }
    #[derive(Args, Debug)]
    struct NestArgs {
        #[command(subcommand)]
        test: Tests,
    }
    #[derive(Subcommand, Debug)]
    enum Tests {
        Pdf {
            #[arg(long)]
            samples: Option<u64>,
        },
        Sample,
    }

    fn tr(args: &[&str]) -> Result<Vec<String>> {
        let mut cmd = <T as clap::CommandFactory>::command();
        translate(&mut cmd, args.iter().map(OsString::from).collect()).map(|v| {
            v.into_iter()
                .map(|s| s.into_string().unwrap())
                .collect::<Vec<_>>()
        })
    }

    #[test]
    fn keywords_become_flags() {
        assert_eq!(
            tr(&[
                "t",
                "do",
                "bsdfmodel=GGX(roughness=0.2)",
                "filename=a.pfm",
                "maskZero"
            ])
            .unwrap(),
            [
                "t",
                "do",
                "--bsdf=GGX(roughness=0.2)",
                "--output=a.pfm",
                "--mask-zero"
            ]
        );
        assert_eq!(
            tr(&[
                "t",
                "do",
                "importanceSampling=false",
                "mask_zero=1",
                "light=[0,0,1]"
            ])
            .unwrap(),
            ["t", "do", "--mask-zero", "--light=[0,0,1]"]
        );
        // global options are keywords of every subcommand; positionals take the value
        assert_eq!(
            tr(&["t", "do", "seed=4", "name=x"]).unwrap(),
            ["t", "do", "--seed=4", "x"]
        );
    }

    #[test]
    fn options_with_an_optional_value_are_switches() {
        assert_eq!(
            tr(&["t", "do", "sampleSphere", "light=1"]).unwrap(),
            ["t", "do", "--sample-sphere", "--light=1"]
        );
        assert_eq!(
            tr(&["t", "do", "sampleSphere=false"]).unwrap(),
            ["t", "do", "--sample-sphere=false"]
        );
        // its flag form does not swallow the next word
        assert_eq!(
            tr(&["t", "do", "--sample-sphere", "maskZero"]).unwrap(),
            ["t", "do", "--sample-sphere", "--mask-zero"]
        );
        let m = <T as clap::CommandFactory>::command()
            .try_get_matches_from(tr(&["t", "do", "sampleSphere"]).unwrap())
            .unwrap();
        let (_, sub) = m.subcommand().unwrap();
        assert_eq!(sub.get_one::<bool>("sample_sphere"), Some(&true));
    }

    #[test]
    fn ordinary_flags_and_their_values_pass_through() {
        let a = [
            "t",
            "do",
            "--bsdf",
            "a=b",
            "-o",
            "x=y.pfm",
            "--light=[1,0,0]",
            "--",
            "k=v",
        ];
        assert_eq!(tr(&a).unwrap(), a);
        // a BSDF string is never a keyword: its "key" is not an identifier
        assert_eq!(
            tr(&["t", "do", "GGX(roughness=0.2)"]).unwrap(),
            ["t", "do", "GGX(roughness=0.2)"]
        );
    }

    #[test]
    fn unknown_keywords_are_named() {
        let e = tr(&["t", "do", "bsdfmodel=x", "colour=red", "size=3"])
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("`colour`, `size`") && e.contains("`t do`"),
            "{e}"
        );
        assert!(e.contains("bsdfmodel") && e.contains("maskZero"), "{e}");
        let e = tr(&["t", "do", "maskZero=maybe"]).unwrap_err().to_string();
        assert!(e.contains("maskZero"), "{e}");
    }

    #[test]
    fn program_name_selects_the_tool() {
        assert_eq!(tool_for_program("/x/y/plotBsdf".as_ref()), Some("plot"));
        assert_eq!(
            tool_for_program("renderSphere".as_ref()),
            Some("render-sphere")
        );
        assert_eq!(tool_for_program("bbm".as_ref()), None);
        let mut cmd = crate::cli::command();
        let out = translate(
            &mut cmd,
            ["/tmp/l/renderSphere", "bsdfmodel=GGX()", "filename=a.pfm"]
                .iter()
                .map(OsString::from)
                .collect(),
        )
        .unwrap();
        assert_eq!(
            out,
            ["bbm", "render-sphere", "--bsdf=GGX()", "--output=a.pfm"]
        );
    }

    #[cfg(unix)]
    #[test]
    fn a_non_utf8_keyword_value_is_named_as_such() {
        use std::os::unix::ffi::OsStringExt;
        let mut cmd = <T as clap::CommandFactory>::command();
        let argv = vec![
            OsString::from("t"),
            OsString::from("do"),
            OsString::from_vec(b"filename=a\xff.pfm".to_vec()),
        ];
        let e = translate(&mut cmd, argv).unwrap_err().to_string();
        assert!(e.contains("`filename=` is not valid UTF-8"), "{e}");
        assert!(e.contains("a\u{FFFD}.pfm"), "{e}");
        // A non-UTF-8 word that names no keyword is left to clap, as before.
        let argv = vec![
            OsString::from("t"),
            OsString::from("do"),
            OsString::from_vec(b"a\xff".to_vec()),
        ];
        assert!(translate(&mut cmd, argv).is_ok());
    }

    #[test]
    fn a_keyword_can_select_a_subcommand() {
        assert_eq!(
            tr(&["t", "nest", "samples=5", "test=pdf"]).unwrap(),
            ["t", "nest", "pdf", "--samples=5"]
        );
        assert_eq!(
            tr(&["t", "nest", "sample"]).unwrap(),
            ["t", "nest", "sample"]
        );
        assert_eq!(
            tr(&["t", "doIt", "maskZero"]).unwrap(),
            ["t", "doIt", "--mask-zero"]
        );
    }
}
