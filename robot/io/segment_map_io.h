#pragma once
// Segment map files: the global segment map the engine builds (engine/mapping/segment_map.h), written by
// `selfloc integrate` as segments.txt and read back by the relocalizer. Plain text, so a person can
// read, diff and edit one:
//   # selfloc segment map v1
//   # any comment
//   ax ay bx by
//   ...
// One directed segment a -> b a line (world frame, metres, the seen side on the left, see
// engine/geometry/segment.h), fields separated by blanks or tabs. '#' starts a comment anywhere; blank lines
// are skipped.
#include <string>
#include <vector>

#include "engine/geometry/segment.h"

namespace selfloc {

inline constexpr const char* kSegmentMapHeader = "# selfloc segment map v1";

// The file's text: the header, `comment` (each of its lines prefixed with "# ", none when empty), then
// one line per segment with 6 decimals (micrometres). Throws InvalidArgument, before anything is
// written, for what readSegmentMap would reject: no segments, a coordinate that is not finite, a
// segment whose ends are equal once printed.
std::string formatSegmentMap(const std::vector<Segment>& segments, const std::string& comment = "");
// formatSegmentMap written via writeFileAtomically (PATH.tmp renamed over PATH); IoError when it
// cannot be.
void writeSegmentMap(const std::string& path, const std::vector<Segment>& segments,
                     const std::string& comment = "");

// Reads a segment map file. ParseError "FILE:LINE: ..." for: a first line that is not the header (a
// "# selfloc segment map vN" of another version says so), a line with other than 4 fields, a field
// that is not a number, NaN or infinity, a segment of zero length, non-text bytes (NUL or control
// characters: a binary file). An empty file, or one without any segment, is a ParseError with line 0.
// A file that cannot be opened (missing, a directory) or read is an IoError.
std::vector<Segment> readSegmentMap(const std::string& path);

}  // namespace selfloc
