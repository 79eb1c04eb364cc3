//! What joint names hint at (spec §13: names only as a hint): which side of the body a joint is
//! on. `LeftArm`, `mixamorig:RightHand`, `LHipJoint`, `RThumb`, `hip_l`, `Hand.R` and `l_knee`
//! say it; `j7` and `LowerBack` do not. Nothing else is read from names: the fitting works the
//! same on a skeleton whose joints are called `j1`, `j2`, ….

/// A side of the body.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Side {
    Left,
    Right,
}

/// The side `name` says, if it says one.
pub fn side_of(name: &str) -> Option<Side> {
    let lower = name.to_ascii_lowercase();
    let (left, right) = (lower.contains("left"), lower.contains("right"));
    if left != right {
        return Some(if left { Side::Left } else { Side::Right });
    }
    let mut side = None;
    for word in words(name) {
        let found = match word.as_str() {
            "l" => Some(Side::Left),
            "r" => Some(Side::Right),
            _ => None,
        };
        if found.is_some() {
            if side.is_some() && side != found {
                return None;
            }
            side = found;
        }
    }
    side
}

/// The words of `name`, lower case: split at anything not a letter or digit, and before an
/// upper-case letter that follows a lower-case one or starts a capitalised word (`LHipJoint` →
/// `l`, `hip`, `joint`).
fn words(name: &str) -> Vec<String> {
    let chars: Vec<char> = name.chars().collect();
    let mut words = Vec::new();
    let mut current = String::new();
    for (k, &c) in chars.iter().enumerate() {
        if !c.is_ascii_alphanumeric() {
            if !current.is_empty() {
                words.push(std::mem::take(&mut current));
            }
            continue;
        }
        let previous = k.checked_sub(1).map(|p| chars[p]);
        let next = chars.get(k + 1).copied();
        let starts_word = c.is_ascii_uppercase()
            && (previous.is_some_and(|p| p.is_ascii_lowercase())
                || (previous.is_some_and(|p| p.is_ascii_uppercase())
                    && next.is_some_and(|n| n.is_ascii_lowercase())));
        if starts_word && !current.is_empty() {
            words.push(std::mem::take(&mut current));
        }
        current.push(c.to_ascii_lowercase());
    }
    if !current.is_empty() {
        words.push(current);
    }
    words
}

/// The side most of `names` say, if more say one side than the other.
pub fn side_of_chain<'a>(names: impl IntoIterator<Item = &'a str>) -> Option<Side> {
    let (mut left, mut right) = (0, 0);
    for name in names {
        match side_of(name) {
            Some(Side::Left) => left += 1,
            Some(Side::Right) => right += 1,
            None => {}
        }
    }
    match left.cmp(&right) {
        std::cmp::Ordering::Greater => Some(Side::Left),
        std::cmp::Ordering::Less => Some(Side::Right),
        std::cmp::Ordering::Equal => None,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn common_ways_of_naming_a_side_are_read_and_others_are_not() {
        for (name, side) in [
            ("LeftArm", Some(Side::Left)),
            ("mixamorig:RightHandThumb2", Some(Side::Right)),
            ("LHipJoint", Some(Side::Left)),
            ("RThumb", Some(Side::Right)),
            ("hip_l", Some(Side::Left)),
            ("Hand.R", Some(Side::Right)),
            ("l_knee", Some(Side::Left)),
            ("LowerBack", None),
            ("j7", None),
            ("Hips", None),
            ("RightLeftThing", None),
            ("lhip", None),
            ("", None),
        ] {
            assert_eq!(side_of(name), side, "{name}");
        }
        assert_eq!(words("LHipJoint"), ["l", "hip", "joint"]);
    }

    #[test]
    fn a_chain_takes_the_side_most_of_its_names_say() {
        assert_eq!(
            side_of_chain(["Hips", "LHipJoint", "LeftUpLeg", "LeftLeg"]),
            Some(Side::Left)
        );
        assert_eq!(side_of_chain(["j1", "j2"]), None);
    }
}
