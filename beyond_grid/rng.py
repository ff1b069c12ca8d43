"""The original's random number generator: PCG32 (XSH-RR), one per episode.

The original (mxgmn/BeyondTheGrid, RandomHelper.cs, class `LCG`) is PCG32
with the default stream 0x9E3779B97F4A7C15, seeded as pcg32_srandom (state
0, one step, add the seed, one step). The level rules, the setup lines and
every draw of the episode share one generator, seeded with the seed number
itself (Settings.SEED + k, so the first evaluation seed is 3): a level and
the draws after it are the original's for that seed.

The draws, as the original makes them:
* `next_int(n)`: `Next(n)`, rejection-sampled: draws below (2^32 - n) % n
  are thrown away, then `u % n`;
* `next_single()`: `NextSingle`, (u >> 8) / 2^24 (a float32 value);
* `next_bool()`: `NextBool`, the low bit of u is 0;
* `uniform(lo, hi)`: lo + (hi - lo) * NextSingle, in float32;
* `direction()`: an angle NextSingle * 2pi, its (cos, sin), in float32
  (`VH.Unit(lcg)` for a created object's heading, `randomDirection`);
* `pick(n)`: `FRandom`, int(n * NextSingle) with a float32 product.

The float32 rounding keeps the drawn *values* the original's (a position,
a heading, a timer); the engine computes with them in float64 from there.

The generator's state is two ints: `copy()` is exact, so a copied episode
state goes on drawing what the original's would.
"""
from __future__ import annotations

import math
import struct

MASK = (1 << 64) - 1
MULTIPLIER = 6364136223846793005
STREAM = 0x9E3779B97F4A7C15            # LCG's default stream
_U32 = 0xFFFFFFFF
_SINGLE = 1.0 / (1 << 24)

_F32 = struct.Struct("<f")


def f32(x: float) -> float:
    """x rounded to float32 (as a Python float); beyond float32's range, +-inf."""
    try:
        return _F32.unpack(_F32.pack(x))[0]
    except OverflowError:
        return math.copysign(math.inf, x)


TAU32 = f32(2.0 * math.pi)              # MathF.Tau (and 2f * MathF.PI)


class PCG32:
    """The original's `LCG`: PCG32 XSH-RR over a 64-bit state."""

    __slots__ = ("state", "inc")

    def __init__(self, seed: int = 0, stream: int = STREAM):
        self.inc = ((stream << 1) | 1) & MASK
        self.state = 0
        self.next_uint()
        self.state = (self.state + (seed & MASK)) & MASK
        self.next_uint()

    @classmethod
    def from_state(cls, state: int, inc: int) -> PCG32:
        g = cls.__new__(cls)
        g.state = state
        g.inc = inc | 1
        return g

    def copy(self) -> PCG32:
        g = PCG32.__new__(PCG32)
        g.state = self.state
        g.inc = self.inc
        return g

    def get_state(self) -> tuple[int, int]:
        return self.state, self.inc

    def __eq__(self, other) -> bool:
        return isinstance(other, PCG32) and self.state == other.state and self.inc == other.inc

    def __hash__(self) -> int:
        return hash((self.state, self.inc))

    def __repr__(self) -> str:
        return f"PCG32(state=0x{self.state:016x}, inc=0x{self.inc:016x})"

    def next_uint(self) -> int:
        old = self.state
        self.state = (old * MULTIPLIER + self.inc) & MASK
        x = (((old >> 18) ^ old) >> 27) & _U32
        rot = old >> 59
        return ((x >> rot) | (x << (-rot & 31))) & _U32

    def next_int(self, n: int) -> int:
        """Next(n): uniform in [0, n), n > 0."""
        if n <= 0:
            raise ValueError("next_int needs n > 0")
        threshold = ((1 << 32) - n) % n
        while True:
            r = self.next_uint()
            if r >= threshold:
                return r % n

    def next_single(self) -> float:
        return (self.next_uint() >> 8) * _SINGLE

    def next_bool(self) -> bool:
        return (self.next_uint() & 1) == 0

    def uniform(self, lo: float, hi: float) -> float:
        """min + (max - min) * NextSingle, each step rounded to float32."""
        lo = f32(lo)
        return f32(lo + f32(f32(f32(hi) - lo) * self.next_single()))

    def direction(self) -> tuple[float, float]:
        """(MathF.Cos(a), MathF.Sin(a)) for a = NextSingle * Tau in float32."""
        a = f32(self.next_single() * TAU32)
        return f32(math.cos(a)), f32(math.sin(a))

    def pick(self, n: int) -> int:
        """FRandom over n items: (int)(n * NextSingle) with a float32 product."""
        return int(f32(n * self.next_single()))
