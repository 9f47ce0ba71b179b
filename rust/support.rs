//! What a disk can rest on.

/// A supporting contact of a disk: another disk, the base, a wall, a fixed obstacle, or
/// nothing.
///
/// At the Python boundary a support is one `int64`: a disk index (>= 0), one of
/// the negative codes [`Support::NONE_CODE`], [`Support::BASE_CODE`],
/// [`Support::LEFT_WALL_CODE`], [`Support::RIGHT_WALL_CODE`], or obstacle `k` as
/// `FIRST_OBSTACLE_CODE − k` (−5, −6, …), or wall `k` as `FIRST_WALL_CODE − k`
/// (−2³³, −2³³ − 1, …: a range of its own, below every obstacle code).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Default)]
pub enum Support {
    /// No support.
    #[default]
    None,
    /// The flat base at `y = 0`.
    Base,
    /// The wall at `x = 0`.
    LeftWall,
    /// The wall at `x = width`.
    RightWall,
    /// The disk with this index.
    Disk(u32),
    /// The fixed obstacle with this index in the scene ([`crate::FixedBodies`]).
    Obstacle(u32),
    /// The wall segment with this index in the scene ([`crate::FixedBodies`]).
    Wall(u32),
}

impl Support {
    /// Code of [`Support::None`].
    pub const NONE_CODE: i64 = -1;
    /// Code of [`Support::Base`].
    pub const BASE_CODE: i64 = -2;
    /// Code of [`Support::LeftWall`].
    pub const LEFT_WALL_CODE: i64 = -3;
    /// Code of [`Support::RightWall`].
    pub const RIGHT_WALL_CODE: i64 = -4;
    /// Code of [`Support::Obstacle`]`(0)`; obstacle `k` is `FIRST_OBSTACLE_CODE - k`.
    pub const FIRST_OBSTACLE_CODE: i64 = -5;
    /// Code of [`Support::Wall`]`(0)`; wall `k` is `FIRST_WALL_CODE - k`. Obstacle codes
    /// go down to `−5 − (2³² − 1)`, so the walls' range starts below it, at `−2³³`.
    pub const FIRST_WALL_CODE: i64 = -(1 << 33);

    /// The integer code used in arrays.
    pub fn code(self) -> i64 {
        match self {
            Support::None => Self::NONE_CODE,
            Support::Base => Self::BASE_CODE,
            Support::LeftWall => Self::LEFT_WALL_CODE,
            Support::RightWall => Self::RIGHT_WALL_CODE,
            Support::Disk(j) => j as i64,
            Support::Obstacle(k) => Self::FIRST_OBSTACLE_CODE - k as i64,
            Support::Wall(k) => Self::FIRST_WALL_CODE - k as i64,
        }
    }

    /// Decodes an array code; `None` for codes that name nothing (a disk or obstacle
    /// index is checked against the number of disks or obstacles by the caller).
    pub fn from_code(code: i64) -> Option<Support> {
        match code {
            Self::NONE_CODE => Some(Support::None),
            Self::BASE_CODE => Some(Support::Base),
            Self::LEFT_WALL_CODE => Some(Support::LeftWall),
            Self::RIGHT_WALL_CODE => Some(Support::RightWall),
            c if c >= 0 && c <= u32::MAX as i64 => Some(Support::Disk(c as u32)),
            c if c <= Self::FIRST_OBSTACLE_CODE && Self::FIRST_OBSTACLE_CODE - c <= u32::MAX as i64 => {
                Some(Support::Obstacle((Self::FIRST_OBSTACLE_CODE - c) as u32))
            }
            c if c <= Self::FIRST_WALL_CODE && Self::FIRST_WALL_CODE - c <= u32::MAX as i64 => {
                Some(Support::Wall((Self::FIRST_WALL_CODE - c) as u32))
            }
            _ => None,
        }
    }

    /// The disk index, if this support is a disk.
    pub fn disk(self) -> Option<u32> {
        match self {
            Support::Disk(j) => Some(j),
            _ => None,
        }
    }

    /// The obstacle index, if this support is a fixed obstacle.
    pub fn obstacle(self) -> Option<u32> {
        match self {
            Support::Obstacle(k) => Some(k),
            _ => None,
        }
    }

    /// True for the supports a disk can roll on: a disk or an obstacle (a circle).
    pub fn is_round(self) -> bool {
        matches!(self, Support::Disk(_) | Support::Obstacle(_))
    }

    /// True unless this is [`Support::None`].
    pub fn is_some(self) -> bool {
        self != Support::None
    }

    /// The wall index, if this support is a wall segment.
    pub fn segment(self) -> Option<u32> {
        match self {
            Support::Wall(k) => Some(k),
            _ => None,
        }
    }

    /// True for the two walls of the box.
    pub fn is_wall(self) -> bool {
        matches!(self, Support::LeftWall | Support::RightWall)
    }
}
