// Internal helpers shared by every reader and writer of tetlod::io: whole-file reads, gzip and
// zlib, base64, bounds-checked cursors over text and bytes, number and token helpers for
// messages, and atomic file output.
// Not installed: readers and writers build on these, users never see them.
#pragma once

#include <charconv>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <string>
#include <string_view>
#include <system_error>
#include <vector>

#include "tetlod/lod/status.h"

namespace tetlod::io::detail {

/// Reads the whole file. kIoError naming the path when it cannot be opened or read.
StatusOr<std::vector<uint8_t>> readFileBytes(const std::string& path);
/// True when `bytes` start with the gzip magic 1f 8b.
bool isGzip(const std::vector<uint8_t>& bytes);
/// Decompresses a gzip stream (all members). Errors name `path` and the compressed byte offset.
/// `max_output` caps the decompressed size (kResourceLimit-like kInvalidArgument past it).
StatusOr<std::vector<uint8_t>> gunzip(const std::vector<uint8_t>& bytes, const std::string& path,
                                      size_t max_output = size_t(1) << 36);
/// At the end of a gzip member that ends at `*in_pos`: true, with *in_pos moved to it, when
/// another member follows (after zero padding); concatenated members are one file, as for
/// gzip(1).
bool nextGzipMember(const std::vector<uint8_t>& bytes, size_t* in_pos);
/// kParseError "path: byte N: corrupt gzip stream (zlib's message)".
Status corruptGzip(const std::string& path, size_t in_pos, const char* zlib_message);
/// readFileBytes, then gunzip when the content is gzip (whatever the extension says).
StatusOr<std::vector<uint8_t>> readMaybeGzipped(const std::string& path);
/// gzip-compresses `bytes` (for writers of .nii.gz / .inr.gz).
std::vector<uint8_t> gzipCompress(const uint8_t* data, size_t size, int level = 6);
/// zlib (RFC 1950) deflate / inflate of one block, as VTK XML uses them.
std::vector<uint8_t> zlibCompress(const uint8_t* data, size_t size, int level = 6);
/// Inflates exactly `expected_size` bytes; an error naming `what` when the data is corrupt or
/// inflates to a different size.
Status zlibUncompress(const uint8_t* data, size_t size, uint8_t* out, size_t expected_size,
                      const std::string& what);
/// Standard base64 (RFC 4648) with padding.
std::string base64Encode(const uint8_t* data, size_t size);
/// Decodes base64, skipping ASCII whitespace. Returns false on any other invalid character or
/// bad padding.
bool base64Decode(std::string_view text, std::vector<uint8_t>* out);
/// Decoded size of the base64 text `text` without decoding (whitespace skipped); used to check
/// announced sizes before allocating.
size_t base64DecodedSize(std::string_view text);

/// Lower-case extension of `path` including the dot, with ".gz" kept as part of it
/// ("a/b.nii.gz" -> ".nii.gz", "m.VTU" -> ".vtu"). Empty when there is none.
std::string extensionOf(const std::string& path);

/// Whitespace-separated tokens over a text buffer, tracking the line number for messages.
class TextCursor {
 public:
  TextCursor(std::string_view text, std::string path) : text_(text), path_(std::move(path)) {}

  /// Next token (skipping whitespace; '#'-comments skipped when comment_char is set).
  /// Returns false at the end of the text.
  bool next(std::string_view* token);
  /// Rest of the current line (without the newline), then moves to the next line.
  /// Returns false at the end of the text.
  bool nextLine(std::string_view* line);
  /// Peeks at the next token without consuming it.
  bool peek(std::string_view* token);
  /// Skips whitespace; true when only whitespace remains.
  bool atEnd();
  /// Line number (1-based) of the position reached.
  size_t line() const { return line_; }
  size_t offset() const { return pos_; }
  void setOffset(size_t pos);
  /// Comment character that starts a comment running to the end of the line (0 = none).
  void setCommentChar(char c) { comment_ = c; }
  std::string_view text() const { return text_; }
  const std::string& path() const { return path_; }

  /// Next token as an integer / double; on failure a parse error naming `what`.
  Status nextInt(int64_t* value, const char* what);
  Status nextDouble(double* value, const char* what);
  /// Expects the next token to equal `word` (case-sensitive).
  Status expect(std::string_view word);

  /// kParseError "path:line: message".
  Status error(const std::string& message) const;
  /// kTruncated "path:line: unexpected end of file, expected <what>".
  Status endOfFile(const std::string& what) const;

 private:
  void skipSpace();
  std::string_view text_;
  std::string path_;
  size_t pos_ = 0;
  size_t line_ = 1;
  char comment_ = 0;
};

/// Bounds-checked little- or big-endian reads over a byte buffer, for binary formats.
class ByteCursor {
 public:
  ByteCursor(const uint8_t* data, size_t size, std::string path)
      : data_(data), size_(size), path_(std::move(path)) {}

  size_t offset() const { return pos_; }
  size_t size() const { return size_; }
  size_t remaining() const { return size_ - pos_; }
  const uint8_t* current() const { return data_ + pos_; }
  /// Moves to `pos`; false (and unchanged) when pos > size.
  bool seek(size_t pos);
  bool skip(size_t n);
  /// True when `count` elements of `elem_size` bytes fit in the remaining bytes (overflow-safe).
  bool canHold(uint64_t count, uint64_t elem_size) const;
  /// Copies n bytes; false (nothing read) when fewer remain.
  bool read(void* out, size_t n);
  /// Reads a T stored little-endian (or big-endian when big_endian is set).
  template <typename T>
  bool readValue(T* out, bool big_endian = false) {
    uint8_t buf[sizeof(T)];
    if (!read(buf, sizeof(T))) return false;
    if (big_endian) {
      for (size_t i = 0; i < sizeof(T) / 2; ++i) std::swap(buf[i], buf[sizeof(T) - 1 - i]);
    }
    std::memcpy(out, buf, sizeof(T));
    return true;
  }

  /// kParseError "path: byte N: message".
  Status error(const std::string& message) const;
  /// kTruncated "path: byte N: file ends after M bytes, expected <what>".
  Status truncated(const std::string& what) const;
  const std::string& path() const { return path_; }

 private:
  const uint8_t* data_;
  size_t size_;
  size_t pos_ = 0;
  std::string path_;
};

/// Parses a whole token as an integer / floating-point number (no trailing characters).
/// Accepts "nan"/"inf" for doubles so that callers can report non-finite values themselves.
bool parseInt(std::string_view token, int64_t* value);
bool parseDouble(std::string_view token, double* value);
/// Parses a whole token straight to float (no double rounding, so written coordinates read
/// back exactly); Fortran exponents and out-of-range values go through parseDouble, the latter
/// becoming +-inf for the caller to report.
bool parseFloat32(std::string_view token, float* value);
/// The float nearest to `v`, when that is finite: values a little above FLT_MAX (such as
/// "3.4028235e38", the shortest text of FLT_MAX) round down to it; false for NaN, infinities and
/// values that round to infinity.
bool toFiniteFloat(double v, float* out);

/// ASCII case-insensitive comparison.
bool equalsNoCase(std::string_view a, std::string_view b);
/// `s` without leading and trailing spaces, tabs and carriage returns.
std::string_view trimBlanks(std::string_view s);
/// "'tok'" clipped to 40 characters ("'tok...'" when longer), bytes outside printable ASCII
/// shown as '?', for messages about untrusted text.
std::string shown(std::string_view token);
/// Shortest text that reads back to the same double (std::to_chars).
std::string shortestText(double value);
/// Value (0..63) of a base64 character, -1 for any other character.
int base64Value(char c);

/// Writes a file atomically: data goes to a temporary file in the same folder, which commit()
/// flushes, fsyncs and renames over `path`. If commit() is never called (an error, an exception,
/// a crash), the temporary file is removed and any previous file at `path` is left whole.
class AtomicFile {
 public:
  AtomicFile() = default;
  ~AtomicFile();
  AtomicFile(const AtomicFile&) = delete;
  AtomicFile& operator=(const AtomicFile&) = delete;

  /// Creates the temporary file next to `path`.
  Status open(const std::string& path);
  /// Buffered writes; errors are sticky and reported by commit().
  void write(const void* data, size_t size);
  void write(std::string_view text) { write(text.data(), text.size()); }
  void writeInt(int64_t value);
  /// Shortest text that reads back to the same float / double.
  void writeFloat(float value);
  void writeDouble(double value);
  template <typename T>
  void writeLE(T value) { write(&value, sizeof(T)); }  // tetlod targets little-endian hosts
  /// Flush, fsync, rename. kIoError naming `path` on any failure (the temp file is removed).
  Status commit();
  /// Removes the temporary file without touching `path`.
  void abandon();
  const std::string& path() const { return path_; }

 private:
  void flushBuffer();
  std::string path_;
  std::string temp_path_;
  std::FILE* file_ = nullptr;
  std::vector<char> buffer_;
  bool failed_ = false;
  int saved_errno_ = 0;
};

/// Writes `bytes` to `path` atomically (AtomicFile in one call).
Status writeFileAtomic(const std::string& path, const void* data, size_t size);

/// Writes the three coordinates p[0], p[1], p[2] separated by single spaces (shortest text).
void writeCoords(AtomicFile& file, const float* p);

}  // namespace tetlod::io::detail
