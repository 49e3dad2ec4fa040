//! Value parsers that more than one command uses (clap `value_parser`s: `Err` is the reason, clap adds
//! the flag and the value).

use rph_core::optics::Colour;

/// The colours of a `--colours` flag, in the order given (a newtype: clap would read a `Vec` field as a
/// repeated flag).
#[derive(Clone, Debug, PartialEq)]
pub struct ColourSet(pub Vec<Colour>);

/// A set of colours as letters r, g, b (either case), in the order given; a colour given twice or an
/// empty set is refused.
pub fn parse_colours(s: &str) -> Result<ColourSet, String> {
    let mut out = Vec::new();
    for ch in s.chars() {
        let c = match ch.to_ascii_lowercase() {
            'r' => Colour::Red,
            'g' => Colour::Green,
            'b' => Colour::Blue,
            _ => return Err(format!("{s:?}: expected letters from r, g, b (e.g. rgb or g)")),
        };
        if out.contains(&c) {
            return Err(format!("{s:?}: colour {ch} given twice"));
        }
        out.push(c);
    }
    if out.is_empty() {
        return Err("empty: expected letters from r, g, b".into());
    }
    Ok(ColourSet(out))
}

/// `WIDTHxHEIGHT` (or `X`), each side in `sides`; `example` goes into the message.
pub fn parse_wxh(s: &str, sides: std::ops::RangeInclusive<u32>, example: &str) -> Result<(u32, u32), String> {
    let bad = || {
        let range = if *sides.end() == u32::MAX {
            format!("at least {}", sides.start())
        } else {
            format!("{}..={}", sides.start(), sides.end())
        };
        format!("{s:?}: expected WIDTHxHEIGHT, e.g. {example}, each {range}")
    };
    let (w, h) = s.split_once(['x', 'X']).ok_or_else(bad)?;
    let side = |v: &str| v.trim().parse::<u32>().ok().filter(|v| sides.contains(v)).ok_or_else(bad);
    Ok((side(w)?, side(h)?))
}

/// `--edge-map COLUMNSxROWS`: gain-map nodes per axis, each 2..=the largest frame side.
pub fn parse_nodes(s: &str) -> Result<(u32, u32), String> {
    parse_wxh(s, 2..=rph_core::optics::MAX_SIDE, "9x6")
}

/// The longest phase period, per side (the largest frame side: a longer one changes nothing).
pub const MAX_PERIOD: u32 = rph_core::optics::MAX_SIDE;

/// `--phase-period`: `P` (square) or `PxQ` (columns x rows), each 1..=[`MAX_PERIOD`].
pub fn parse_period(s: &str) -> Result<rph_core::phase::Period, String> {
    let (x, y) = match s.trim().parse::<u32>() {
        Ok(p) => (p, p),
        Err(_) => parse_wxh(s, 1..=MAX_PERIOD, "64 or 64x32")?,
    };
    if !(1..=MAX_PERIOD).contains(&x) {
        return Err(format!("{s:?}: expected a period in 1..={MAX_PERIOD} (P or PxQ)"));
    }
    rph_core::phase::Period::new(x, y).ok_or_else(|| format!("{s:?}: a period must be at least 1"))
}

/// The most seconds `--hold-s` takes (about 11.6 days: long enough for any showing, short enough that
/// `Duration::from_secs_f64` and the poll count cannot overflow).
pub const MAX_HOLD_S: f64 = 1e6;

/// `--hold-s`: seconds in 0..=[`MAX_HOLD_S`], finite.
pub fn parse_hold_seconds(s: &str) -> Result<f64, String> {
    let v: f64 = s.trim().parse().map_err(|_| format!("{s:?}: expected a number of seconds"))?;
    if !(0.0..=MAX_HOLD_S).contains(&v) {
        return Err(format!("{s:?}: must be 0..=1000000 seconds"));
    }
    Ok(v)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn periods_square_or_rectangular_never_zero() {
        let p = parse_period("64").unwrap();
        assert_eq!((p.x(), p.y()), (64, 64));
        let p = parse_period("128x32").unwrap();
        assert_eq!((p.x(), p.y()), (128, 32));
        for bad in ["0", "0x8", "8x0", "-1", "x", "", "99999999"] {
            assert!(parse_period(bad).is_err(), "{bad}");
        }
    }

    #[test]
    fn hold_seconds_finite_and_in_range() {
        assert_eq!(parse_hold_seconds("0"), Ok(0.0));
        assert_eq!(parse_hold_seconds("2.5"), Ok(2.5));
        assert_eq!(parse_hold_seconds("1e6"), Ok(1e6));
        for bad in ["nan", "inf", "-1", "1000001", "", "x"] {
            assert!(parse_hold_seconds(bad).is_err(), "{bad}");
        }
    }

    #[test]
    fn colours_in_order_either_case_never_twice() {
        use Colour::{Blue, Green, Red};
        assert_eq!(parse_colours("gr"), Ok(ColourSet(vec![Green, Red])));
        // The two parsers this replaces disagreed here: `rph holo` refused upper case and `rph train`
        // merged repeats; both now take either case and refuse a repeat, even in other case.
        assert_eq!(parse_colours("RGB"), Ok(ColourSet(vec![Red, Green, Blue])));
        assert!(parse_colours("rr").unwrap_err().contains("given twice"));
        assert!(parse_colours("rR").unwrap_err().contains("given twice"));
        assert!(parse_colours("").is_err());
        assert!(parse_colours("rgx").unwrap_err().contains("r, g, b"));
    }

    #[test]
    fn sizes_within_their_range() {
        assert_eq!(parse_wxh("640x400", 16..=4096, "640x400"), Ok((640, 400)));
        assert_eq!(parse_wxh(" 32 X 16 ", 16..=4096, "640x400"), Ok((32, 16)));
        assert_eq!(parse_wxh("1x1", 1..=u32::MAX, "256x160"), Ok((1, 1)));
        let e = parse_wxh("0x0", 1..=u32::MAX, "256x160").unwrap_err();
        assert!(e.contains("each at least 1") && e.contains("\"0x0\""), "{e}");
        let e = parse_wxh("8x400", 16..=4096, "640x400").unwrap_err();
        assert!(e.contains("16..=4096"), "{e}");
        assert!(parse_wxh("big", 16..=4096, "640x400").is_err());
    }
}
