//! `bbm list`: the clap arguments, translated into [`ListOptions`].

use crate::tools::list::ListOptions;

/// Options of `bbm list`.
#[derive(Debug, Clone, Default, clap::Args)]
pub struct ListArgs {
    /// Show one model in detail.
    pub name: Option<String>,
    /// List the materials of a fit file: a shipped name (e.g. `ngan_ward`) or a path ending in
    /// `.fit`. Without a value, list the shipped fit files.
    #[arg(long, value_name = "FILE", num_args = 0..=1, default_missing_value = "")]
    pub fits: Option<String>,
}

impl ListArgs {
    /// The tool's options.
    pub fn options(self) -> ListOptions {
        ListOptions {
            name: self.name,
            fits: self.fits,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[derive(clap::Parser)]
    struct Cli {
        #[command(flatten)]
        list: ListArgs,
    }

    fn parse(args: &[&str]) -> ListOptions {
        use clap::Parser;
        Cli::try_parse_from(std::iter::once("list").chain(args.iter().copied()))
            .unwrap()
            .list
            .options()
    }

    #[test]
    fn command_line_forms() {
        let a = parse(&[]);
        assert_eq!((a.name, a.fits), (None, None));
        let a = parse(&["GGX"]);
        assert_eq!((a.name.as_deref(), a.fits), (Some("GGX"), None));
        let a = parse(&["--fits"]);
        assert_eq!((a.name, a.fits.as_deref()), (None, Some("")));
        let a = parse(&["--fits", "ngan_ward"]);
        assert_eq!((a.name, a.fits.as_deref()), (None, Some("ngan_ward")));
        let a = parse(&["--fits=dir/my.fit"]);
        assert_eq!(a.fits.as_deref(), Some("dir/my.fit"));
    }
}
