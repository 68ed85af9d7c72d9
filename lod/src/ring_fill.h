// Internal: the ring sweep of the hole filler (hole_filling.cpp), Hong, Yan, Shi 2000, sections
// 3.4-3.5 (Fig. 7-10). The ring between a closed lateral band of a simplified slab and a core
// wall (or a single arris) is swept by a front (p0, q0, p1, q1): p0 / p1 the bottom / top vertex
// of the current lateral edge, q0 / q1 the bottom / top vertex of the wall point the front rests
// on. The front is two triangles, cut by one of its diagonals:
//   D_a = q0-p1: triangles (p0, q0, p1), (q0, q1, p1);
//   D_b = p0-q1: triangles (p0, q0, q1), (p0, q1, p1),
// each oriented toward the unswept side. A move advances one of the four vertices v -> v' along
// its loop (p0 over a T0-triangle, p1 over a T1-triangle, q0 / q1 along the wall in the order
// its Kuhn diagonals impose): every front triangle holding v becomes the tet (triangle, v'), so
// the paper's moves cost one tet (v in one triangle: the T0-tet V00 V01 M0i V10 of Fig. 8a needs
// D_a, the T1-tet needs D_b, and the pentahedron of Fig. 7 is q1, flip, q0 or the reverse) and an
// advance in the other diagonal costs two. Switching the diagonal is the T2-tet (p0, q0, p1, q1).
//
// The order of moves is chosen by dynamic programming over (contour moves done, wall moves
// done, diagonal): fewest tets, then fewest two-tet advances, with every tet positive (exact
// orient3d). The unit/arris matching of section 3.4 enters as windows: the moves of unit k are
// made while the wall front stands within the window around its matched arris.
//
// Why the result is valid: the sweep's tets telescope (each new front triangle is a face of the
// next tet on it) and the front ends where it started, so the tets' boundary is exactly the
// band, the wall triangles and triangles on the two planes. Those plane triangles are faces of
// positive tets with their apex on the other plane, so each is positive in 2D; with boundary
// contour minus wall loop, they cover the ring's plane section exactly once (degree argument).
// Band, wall and plane triangles then bound the ring, embedded, and positive tets with that
// boundary cover it exactly once.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <utility>
#include <vector>

namespace tetlod::lod::detail {

/// One lateral triangle crossed by the front: a T0-triangle advances p0 to `to`, a
/// T1-triangle advances p1 to `to`.
struct RingContourMove {
  bool t0 = true;
  uint32_t to = 0;
};

/// A ring to sweep, in a vertex index space whose coordinates are `xyz` (3 per vertex).
struct RingProblem {
  const std::vector<double>* xyz = nullptr;
  uint32_t p0 = 0;  ///< start lateral edge: bottom vertex
  uint32_t p1 = 0;  ///< start lateral edge: top vertex
  /// The band's triangles from the start edge on; after the last the front is back at (p0, p1).
  std::vector<RingContourMove> contour;
  /// The wall's arrises from the start arris on (wall order, core on the left): bottom and top
  /// vertex. One arris and no wall moves for the degenerate core.
  std::vector<uint32_t> arris_bottom;
  std::vector<uint32_t> arris_top;
  /// False for the degenerate core (a single arris, nothing to walk).
  bool wall_loop = true;
  /// Per wall quad r (arris r -> r + 1, cyclically): 1 when its Kuhn diagonal joins the bottom of
  /// arris r to the top of arris r + 1, so that the top end advances first.
  std::vector<uint8_t> top_first;
  /// Per contour move: the wall positions (wall moves done, 0 .. 2 * arrises) where it may be
  /// made. Non-decreasing in both bounds.
  std::vector<uint32_t> window_lo;
  std::vector<uint32_t> window_hi;
  /// Pocket moves (see below) of at most this many lateral triangles; 0: none.
  uint32_t max_pocket_moves = 16;
  /// Where contour[0] lies along its closed band (the contour is the band from there on): the
  /// pocket cache is kept by band position, so that sweeps from other starts share it.
  size_t contour_offset = 0;
};

// Pocket moves (ears): a run of consecutive contour moves i .. i + k - 1 whose bottom chain
// a_0 .. a_m (m >= 2) and / or top chain t_0 .. t_u (u >= 2) is replaced by its chord a_0 -> a_m
// (t_0 -> t_u): the pocket between the run's lateral triangles and the "virtual" triangles of the
// shortened run (the chord's triangle and the other chain's triangles, in one of the orders that
// interleave them) is filled first by a small sweep of its own, then the front makes the virtual
// moves in one go. A single contour ear (a, b, c) under one apex t is the pocket of two T0-moves
// a -> b -> c with the one tet (a, b, c, t); a convex corner of a vertical voxel band is the prism
// over (a, b, c) (bottom and top chords); a staircase is a pocket of several ears. So a notch of
// the contour that faces away from every wall point is cut off before the front passes it.
//
// The pocket's own sweep starts and ends with a degenerate front (p0 = q0 = a_0, p1 = q1 = t_0 at
// the start, a_m / t_u at the end): a tet with a repeated vertex is the zero chain, emitted as
// nothing, and every real tet must be positive. The telescoping argument then holds as for the
// ring: the pocket tets' boundary is the run's lateral triangles, the virtual triangles
// (reversed) and plane triangles, so the ring's tets together still have boundary band + wall +
// plane triangles, and the degree argument applies unchanged (it needs no test that an ear holds
// no other vertex: positive plane triangles whose boundary is the ring's contour cover it once).
// Pockets cost their tets, so the sweep uses them only where the paper's moves alone cannot stay
// positive.

/// What a sweep emitted.
struct RingSweep {
  std::vector<uint32_t> tets;  ///< 4 vertex indices per tet, each positively oriented
  size_t flips = 0;            ///< T2-tets that switch the front's diagonal
  size_t split_advances = 0;   ///< advances made in the other diagonal (two tets each)
  size_t wall_quads = 0;       ///< wall quads swept (the pentahedra between arrises)
  size_t pockets = 0;          ///< pocket moves made (ears cut off the contour)
  size_t pocket_tets = 0;      ///< tets inside those pockets
};

/// A pocket move found for a contour (see above): contour moves first .. first + count - 1
/// replaced by `virtual_moves` (slot 0: the bottom front vertex moves, 2: the top one), after the
/// pocket's own tets.
struct RingPocket {
  size_t first = 0, count = 0;
  std::vector<std::pair<int, uint32_t>> virtual_moves;  // (slot, to)
  std::vector<uint32_t> tets;
};

/// The pockets of one closed band's contour, kept between sweeps of that band from any start
/// (contour_offset), against other walls or windows: per run of the band (the position of its
/// first move and its count) the pockets found for it, searched the first time a sweep needs
/// them. A pocket depends only on the run's vertices, the same from every start.
struct RingPocketCache {
  size_t band_size = 0;
  uint32_t max_moves = 0;
  /// Per run (position * (max_moves + 1) + count): its pockets in `found`, from `begin` on;
  /// count kNotSearched when not searched yet.
  struct Run {
    uint32_t begin = 0;
    uint32_t count = kNotSearched;
  };
  static constexpr uint32_t kNotSearched = UINT32_MAX;
  std::vector<Run> runs;
  std::vector<RingPocket> found;  ///< `first` 0: the run's first move
};

/// The cheapest valid sweep of `problem` within its windows. False, with the reason in `why`,
/// when no order of moves keeps every tet positive, or when the search would visit more than
/// `max_states` states. `cache`, when given, must only be shared by problems whose contours
/// are the same closed band (from any start).
bool sweepRing(const RingProblem& problem, size_t max_states, RingSweep* out, std::string* why,
               RingPocketCache* cache = nullptr);

}  // namespace tetlod::lod::detail
