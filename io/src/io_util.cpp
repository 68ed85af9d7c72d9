#include "io_util.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>
#include <zlib.h>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cfloat>
#include <cmath>
#include <limits>
#include <random>

namespace tetlod::io::detail {

static_assert(__BYTE_ORDER__ == __ORDER_LITTLE_ENDIAN__, "tetlod::io assumes a little-endian host");

namespace {
std::string errnoText(int err) { return std::strerror(err); }
}  // namespace

StatusOr<std::vector<uint8_t>> readFileBytes(const std::string& path) {
  std::FILE* f = std::fopen(path.c_str(), "rb");
  if (!f) return Status(StatusCode::kIoError, path + ": cannot open: " + errnoText(errno));
  struct stat st;
  if (fstat(fileno(f), &st) != 0 || S_ISDIR(st.st_mode)) {
    std::fclose(f);
    return Status(StatusCode::kIoError, path + ": not a regular file");
  }
  std::vector<uint8_t> bytes;
  if (st.st_size > 0) bytes.reserve(size_t(st.st_size));
  uint8_t buf[1 << 16];
  size_t n;
  while ((n = std::fread(buf, 1, sizeof buf, f)) > 0) bytes.insert(bytes.end(), buf, buf + n);
  bool bad = std::ferror(f) != 0;
  int err = errno;
  std::fclose(f);
  if (bad) return Status(StatusCode::kIoError, path + ": read failed: " + errnoText(err));
  return bytes;
}

bool isGzip(const std::vector<uint8_t>& bytes) {
  return bytes.size() >= 2 && bytes[0] == 0x1f && bytes[1] == 0x8b;
}

StatusOr<std::vector<uint8_t>> gunzip(const std::vector<uint8_t>& bytes, const std::string& path,
                                      size_t max_output) {
  z_stream zs;
  std::memset(&zs, 0, sizeof zs);
  if (inflateInit2(&zs, 15 + 16) != Z_OK) {
    return Status(StatusCode::kInternal, path + ": zlib inflateInit2 failed");
  }
  std::vector<uint8_t> out;
  out.resize(std::min<size_t>(std::max<size_t>(bytes.size() * 4, 1 << 16), max_output));
  size_t in_pos = 0;
  size_t out_pos = 0;
  int ret = Z_OK;
  while (true) {
    if (out_pos == out.size()) {
      if (out.size() >= max_output) {
        inflateEnd(&zs);
        return Status(StatusCode::kInvalidArgument,
                      path + ": gzip data inflates past the limit of " +
                          std::to_string(max_output) + " bytes");
      }
      out.resize(std::min(out.size() * 2, max_output));
    }
    size_t in_chunk = std::min<size_t>(bytes.size() - in_pos, 1u << 30);
    size_t out_chunk = std::min<size_t>(out.size() - out_pos, 1u << 30);
    zs.next_in = const_cast<Bytef*>(bytes.data() + in_pos);
    zs.avail_in = uInt(in_chunk);
    zs.next_out = out.data() + out_pos;
    zs.avail_out = uInt(out_chunk);
    ret = inflate(&zs, Z_NO_FLUSH);
    in_pos += in_chunk - zs.avail_in;
    out_pos += out_chunk - zs.avail_out;
    if (ret == Z_STREAM_END) {
      if (nextGzipMember(bytes, &in_pos)) {
        inflateReset(&zs);
        continue;
      }
      break;
    }
    if (ret == Z_BUF_ERROR && in_pos == bytes.size() && zs.avail_out != 0) {
      inflateEnd(&zs);
      return Status(StatusCode::kTruncated, path + ": gzip stream ends early at byte " +
                                                std::to_string(in_pos) +
                                                " (the file is truncated)");
    }
    if (ret != Z_OK && ret != Z_BUF_ERROR) {
      Status corrupt = corruptGzip(path, in_pos, zs.msg);
      inflateEnd(&zs);
      return corrupt;
    }
  }
  inflateEnd(&zs);
  out.resize(out_pos);
  out.shrink_to_fit();
  return out;
}

bool nextGzipMember(const std::vector<uint8_t>& bytes, size_t* in_pos) {
  size_t rest = *in_pos;
  while (rest < bytes.size() && bytes[rest] == 0) ++rest;
  if (rest + 2 <= bytes.size() && bytes[rest] == 0x1f && bytes[rest + 1] == 0x8b) {
    *in_pos = rest;
    return true;
  }
  return false;
}

Status corruptGzip(const std::string& path, size_t in_pos, const char* zlib_message) {
  const std::string msg = zlib_message ? zlib_message : "corrupt data";
  return Status(StatusCode::kParseError,
                path + ": byte " + std::to_string(in_pos) + ": corrupt gzip stream (" + msg + ")");
}

StatusOr<std::vector<uint8_t>> readMaybeGzipped(const std::string& path) {
  auto bytes = readFileBytes(path);
  if (!bytes) return bytes.status();
  if (!isGzip(*bytes)) return bytes;
  return gunzip(*bytes, path);
}

namespace {
std::vector<uint8_t> deflateWith(const uint8_t* data, size_t size, int level, int window_bits) {
  z_stream zs;
  std::memset(&zs, 0, sizeof zs);
  deflateInit2(&zs, level, Z_DEFLATED, window_bits, 8, Z_DEFAULT_STRATEGY);
  std::vector<uint8_t> out(deflateBound(&zs, uLong(size)) + 64);
  size_t in_pos = 0, out_pos = 0;
  int ret;
  do {
    size_t in_chunk = std::min<size_t>(size - in_pos, 1u << 30);
    if (out.size() - out_pos < 1024) out.resize(out.size() * 2);
    size_t out_chunk = std::min<size_t>(out.size() - out_pos, 1u << 30);
    zs.next_in = const_cast<Bytef*>(data + in_pos);
    zs.avail_in = uInt(in_chunk);
    zs.next_out = out.data() + out_pos;
    zs.avail_out = uInt(out_chunk);
    bool last = in_pos + in_chunk == size;
    ret = deflate(&zs, last ? Z_FINISH : Z_NO_FLUSH);
    in_pos += in_chunk - zs.avail_in;
    out_pos += out_chunk - zs.avail_out;
  } while (ret != Z_STREAM_END);
  deflateEnd(&zs);
  out.resize(out_pos);
  return out;
}
}  // namespace

std::vector<uint8_t> gzipCompress(const uint8_t* data, size_t size, int level) {
  return deflateWith(data, size, level, 15 + 16);
}

std::vector<uint8_t> zlibCompress(const uint8_t* data, size_t size, int level) {
  return deflateWith(data, size, level, 15);
}

Status zlibUncompress(const uint8_t* data, size_t size, uint8_t* out, size_t expected_size,
                      const std::string& what) {
  z_stream zs;
  std::memset(&zs, 0, sizeof zs);
  if (inflateInit(&zs) != Z_OK) return Status(StatusCode::kInternal, what + ": inflateInit failed");
  size_t in_pos = 0, out_pos = 0;
  int ret = Z_OK;
  while (true) {
    size_t in_chunk = std::min<size_t>(size - in_pos, 1u << 30);
    size_t out_chunk = std::min<size_t>(expected_size - out_pos, 1u << 30);
    uint8_t dummy;
    zs.next_in = const_cast<Bytef*>(data + in_pos);
    zs.avail_in = uInt(in_chunk);
    zs.next_out = out_chunk ? out + out_pos : &dummy;
    zs.avail_out = uInt(out_chunk ? out_chunk : 1);
    ret = inflate(&zs, Z_NO_FLUSH);
    in_pos += in_chunk - zs.avail_in;
    if (out_chunk) {
      out_pos += out_chunk - zs.avail_out;
    } else if (zs.avail_out == 0) {
      inflateEnd(&zs);
      return Status(StatusCode::kParseError,
                    what + ": zlib block inflates to more than the announced " +
                        std::to_string(expected_size) + " bytes");
    }
    if (ret == Z_STREAM_END) break;
    if (ret == Z_BUF_ERROR && in_pos == size) {
      inflateEnd(&zs);
      return Status(StatusCode::kTruncated, what + ": zlib block is truncated");
    }
    if (ret != Z_OK && ret != Z_BUF_ERROR) {
      std::string msg = zs.msg ? zs.msg : "corrupt data";
      inflateEnd(&zs);
      return Status(StatusCode::kParseError, what + ": corrupt zlib block (" + msg + ")");
    }
  }
  inflateEnd(&zs);
  if (out_pos != expected_size) {
    return Status(StatusCode::kParseError, what + ": zlib block inflates to " +
                                               std::to_string(out_pos) + " bytes, expected " +
                                               std::to_string(expected_size));
  }
  return Status::ok();
}

int base64Value(char c) {
  if (c >= 'A' && c <= 'Z') return c - 'A';
  if (c >= 'a' && c <= 'z') return c - 'a' + 26;
  if (c >= '0' && c <= '9') return c - '0' + 52;
  if (c == '+') return 62;
  if (c == '/') return 63;
  return -1;
}

namespace {
const char kB64[] = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
bool isSpace(char c) { return c == ' ' || c == '\t' || c == '\n' || c == '\r' || c == '\f' || c == '\v'; }
}  // namespace

std::string base64Encode(const uint8_t* data, size_t size) {
  std::string out;
  out.reserve((size + 2) / 3 * 4);
  size_t i = 0;
  for (; i + 3 <= size; i += 3) {
    uint32_t v = (uint32_t(data[i]) << 16) | (uint32_t(data[i + 1]) << 8) | data[i + 2];
    out += kB64[(v >> 18) & 63];
    out += kB64[(v >> 12) & 63];
    out += kB64[(v >> 6) & 63];
    out += kB64[v & 63];
  }
  if (size - i == 1) {
    uint32_t v = uint32_t(data[i]) << 16;
    out += kB64[(v >> 18) & 63];
    out += kB64[(v >> 12) & 63];
    out += "==";
  } else if (size - i == 2) {
    uint32_t v = (uint32_t(data[i]) << 16) | (uint32_t(data[i + 1]) << 8);
    out += kB64[(v >> 18) & 63];
    out += kB64[(v >> 12) & 63];
    out += kB64[(v >> 6) & 63];
    out += '=';
  }
  return out;
}

bool base64Decode(std::string_view text, std::vector<uint8_t>* out) {
  out->clear();
  out->reserve(base64DecodedSize(text));
  uint32_t acc = 0;
  int bits = 0;
  int pad = 0;
  for (char c : text) {
    if (isSpace(c)) continue;
    if (c == '=') {
      ++pad;
      continue;
    }
    if (pad) return false;  // data after padding
    int v = base64Value(c);
    if (v < 0) return false;
    acc = (acc << 6) | uint32_t(v);
    bits += 6;
    if (bits >= 8) {
      bits -= 8;
      out->push_back(uint8_t((acc >> bits) & 0xff));
    }
  }
  return pad <= 2;
}

size_t base64DecodedSize(std::string_view text) {
  size_t chars = 0;
  for (char c : text) {
    if (!isSpace(c) && c != '=') ++chars;
  }
  return chars * 6 / 8;
}

std::string extensionOf(const std::string& path) {
  size_t slash = path.find_last_of('/');
  std::string name = slash == std::string::npos ? path : path.substr(slash + 1);
  std::transform(name.begin(), name.end(), name.begin(),
                 [](unsigned char c) { return char(std::tolower(c)); });
  auto ext = [&](const std::string& n) -> std::string {
    size_t dot = n.find_last_of('.');
    if (dot == std::string::npos || dot == 0) return "";
    return n.substr(dot);
  };
  std::string e = ext(name);
  if (e == ".gz") {
    std::string inner = ext(name.substr(0, name.size() - 3));
    return inner + e;
  }
  return e;
}

// ---------------------------------------------------------------- TextCursor

void TextCursor::skipSpace() {
  while (pos_ < text_.size()) {
    char c = text_[pos_];
    if (c == '\n') {
      ++line_;
      ++pos_;
    } else if (isSpace(c)) {
      ++pos_;
    } else if (comment_ && c == comment_) {
      while (pos_ < text_.size() && text_[pos_] != '\n') ++pos_;
    } else {
      break;
    }
  }
}

bool TextCursor::next(std::string_view* token) {
  skipSpace();
  if (pos_ >= text_.size()) return false;
  size_t start = pos_;
  while (pos_ < text_.size() && !isSpace(text_[pos_])) ++pos_;
  *token = text_.substr(start, pos_ - start);
  return true;
}

bool TextCursor::peek(std::string_view* token) {
  size_t pos = pos_, line = line_;
  bool ok = next(token);
  pos_ = pos;
  line_ = line;
  return ok;
}

bool TextCursor::nextLine(std::string_view* line) {
  if (pos_ >= text_.size()) return false;
  size_t start = pos_;
  while (pos_ < text_.size() && text_[pos_] != '\n') ++pos_;
  size_t end = pos_;
  if (end > start && text_[end - 1] == '\r') --end;
  *line = text_.substr(start, end - start);
  if (pos_ < text_.size()) {
    ++pos_;
    ++line_;
  }
  return true;
}

bool TextCursor::atEnd() {
  skipSpace();
  return pos_ >= text_.size();
}

void TextCursor::setOffset(size_t pos) {
  pos = std::min(pos, text_.size());
  if (pos >= pos_) {
    line_ += size_t(std::count(text_.begin() + pos_, text_.begin() + pos, '\n'));
  } else {
    line_ = 1 + size_t(std::count(text_.begin(), text_.begin() + pos, '\n'));
  }
  pos_ = pos;
}

Status TextCursor::nextInt(int64_t* value, const char* what) {
  std::string_view tok;
  if (!next(&tok)) return endOfFile(what);
  if (!parseInt(tok, value)) {
    return error("expected " + std::string(what) + ", found '" + std::string(tok.substr(0, 40)) + "'");
  }
  return Status::ok();
}

Status TextCursor::nextDouble(double* value, const char* what) {
  std::string_view tok;
  if (!next(&tok)) return endOfFile(what);
  if (!parseDouble(tok, value)) {
    return error("expected " + std::string(what) + ", found '" + std::string(tok.substr(0, 40)) + "'");
  }
  return Status::ok();
}

Status TextCursor::expect(std::string_view word) {
  std::string_view tok;
  if (!next(&tok)) return endOfFile("'" + std::string(word) + "'");
  if (tok != word) {
    return error("expected '" + std::string(word) + "', found '" + std::string(tok.substr(0, 40)) + "'");
  }
  return Status::ok();
}

Status TextCursor::error(const std::string& message) const {
  return Status(StatusCode::kParseError, path_ + ":" + std::to_string(line_) + ": " + message);
}

Status TextCursor::endOfFile(const std::string& what) const {
  return Status(StatusCode::kTruncated, path_ + ":" + std::to_string(line_) +
                                            ": unexpected end of file, expected " + what);
}

// ---------------------------------------------------------------- ByteCursor

bool ByteCursor::seek(size_t pos) {
  if (pos > size_) return false;
  pos_ = pos;
  return true;
}

bool ByteCursor::skip(size_t n) {
  if (n > remaining()) return false;
  pos_ += n;
  return true;
}

bool ByteCursor::canHold(uint64_t count, uint64_t elem_size) const {
  if (elem_size == 0) return true;
  return count <= uint64_t(remaining()) / elem_size;
}

bool ByteCursor::read(void* out, size_t n) {
  if (n > remaining()) return false;
  if (n) std::memcpy(out, data_ + pos_, n);
  pos_ += n;
  return true;
}

Status ByteCursor::error(const std::string& message) const {
  return Status(StatusCode::kParseError, path_ + ": byte " + std::to_string(pos_) + ": " + message);
}

Status ByteCursor::truncated(const std::string& what) const {
  return Status(StatusCode::kTruncated, path_ + ": byte " + std::to_string(pos_) +
                                            ": file ends after " + std::to_string(size_) +
                                            " bytes, expected " + what);
}

// ---------------------------------------------------------------- numbers

bool parseInt(std::string_view token, int64_t* value) {
  if (token.empty()) return false;
  const char* b = token.data();
  const char* e = b + token.size();
  if (*b == '+') ++b;
  auto r = std::from_chars(b, e, *value);
  return r.ec == std::errc() && r.ptr == e;
}

bool parseDouble(std::string_view token, double* value) {
  if (token.empty()) return false;
  const char* b = token.data();
  const char* e = b + token.size();
  if (*b == '+') ++b;
  auto r = std::from_chars(b, e, *value);
  if (r.ec == std::errc() && r.ptr == e) return true;
  if (r.ec == std::errc::result_out_of_range && r.ptr == e) {
    // Overflow to +-inf or underflow to 0, as strtod does; callers reject non-finite values.
    *value = std::strtod(std::string(token).c_str(), nullptr);
    return true;
  }
  // Fortran-style exponents ("1.0D+03") appear in some MEDIT and TetGen files.
  std::string t(token);
  bool changed = false;
  for (char& c : t) {
    if (c == 'd' || c == 'D') {
      c = 'e';
      changed = true;
    }
  }
  if (!changed) return false;
  r = std::from_chars(t.data(), t.data() + t.size(), *value);
  return r.ec == std::errc() && r.ptr == t.data() + t.size();
}

bool parseFloat32(std::string_view token, float* value) {
  const char* b = token.data();
  const char* e = b + token.size();
  if (b != e && *b == '+') ++b;
  auto r = std::from_chars(b, e, *value);
  if (r.ec == std::errc() && r.ptr == e) return true;
  double d;
  if (!parseDouble(token, &d)) return false;
  if (std::isfinite(d) && std::fabs(d) > double(std::numeric_limits<float>::max())) {
    *value =
        d > 0 ? std::numeric_limits<float>::infinity() : -std::numeric_limits<float>::infinity();
  } else {
    *value = float(d);
  }
  return true;
}

bool toFiniteFloat(double v, float* out) {
  constexpr double kHalfUlpAboveMax = 10141204801825835211973625643008.0;  // 2^103
  if (!std::isfinite(v) || !(std::fabs(v) < double(FLT_MAX) + kHalfUlpAboveMax)) return false;
  *out = std::fabs(v) <= double(FLT_MAX) ? float(v) : std::copysign(FLT_MAX, float(v > 0 ? 1 : -1));
  return true;
}

std::string shortestText(double value) {
  char buf[32];
  auto r = std::to_chars(buf, buf + sizeof buf, value);
  return std::string(buf, r.ptr);
}

// ---------------------------------------------------------------- text

bool equalsNoCase(std::string_view a, std::string_view b) {
  if (a.size() != b.size()) return false;
  for (size_t i = 0; i < a.size(); ++i) {
    if (std::tolower(static_cast<unsigned char>(a[i])) !=
        std::tolower(static_cast<unsigned char>(b[i]))) {
      return false;
    }
  }
  return true;
}

std::string_view trimBlanks(std::string_view s) {
  while (!s.empty() && (s.front() == ' ' || s.front() == '\t' || s.front() == '\r'))
    s.remove_prefix(1);
  while (!s.empty() && (s.back() == ' ' || s.back() == '\t' || s.back() == '\r'))
    s.remove_suffix(1);
  return s;
}

std::string shown(std::string_view token) {
  std::string s(token.substr(0, 40));
  for (char& c : s) {
    if (static_cast<unsigned char>(c) < 0x20 || static_cast<unsigned char>(c) > 0x7e) c = '?';
  }
  return "'" + s + (token.size() > 40 ? "...'" : "'");
}

// ---------------------------------------------------------------- AtomicFile

AtomicFile::~AtomicFile() { abandon(); }

Status AtomicFile::open(const std::string& path) {
  abandon();
  path_ = path;
  failed_ = false;
  saved_errno_ = 0;
  std::random_device rd;
  for (int attempt = 0; attempt < 16; ++attempt) {
    char suffix[32];
    std::snprintf(suffix, sizeof suffix, ".tmp%08x", unsigned(rd()));
    temp_path_ = path + suffix;
    int fd = ::open(temp_path_.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0644);
    if (fd < 0) {
      if (errno == EEXIST) continue;
      int err = errno;
      temp_path_.clear();
      return Status(StatusCode::kIoError, path + ": cannot create file: " + errnoText(err));
    }
    file_ = ::fdopen(fd, "wb");
    if (!file_) {
      ::close(fd);
      ::unlink(temp_path_.c_str());
      temp_path_.clear();
      return Status(StatusCode::kIoError, path + ": cannot open file for writing");
    }
    buffer_.reserve(1 << 20);
    return Status::ok();
  }
  temp_path_.clear();
  return Status(StatusCode::kIoError, path + ": cannot create a temporary file next to it");
}

void AtomicFile::flushBuffer() {
  if (!file_ || buffer_.empty()) return;
  if (!failed_ && std::fwrite(buffer_.data(), 1, buffer_.size(), file_) != buffer_.size()) {
    failed_ = true;
    saved_errno_ = errno;
  }
  buffer_.clear();
}

void AtomicFile::write(const void* data, size_t size) {
  if (!file_ || failed_) return;
  const char* p = static_cast<const char*>(data);
  if (buffer_.size() + size > (1 << 20)) flushBuffer();
  if (size > (1 << 20)) {
    if (std::fwrite(p, 1, size, file_) != size) {
      failed_ = true;
      saved_errno_ = errno;
    }
    return;
  }
  buffer_.insert(buffer_.end(), p, p + size);
}

void AtomicFile::writeInt(int64_t value) {
  char buf[24];
  auto r = std::to_chars(buf, buf + sizeof buf, value);
  write(buf, size_t(r.ptr - buf));
}

void AtomicFile::writeFloat(float value) {
  char buf[32];
  auto r = std::to_chars(buf, buf + sizeof buf, value);
  write(buf, size_t(r.ptr - buf));
}

void AtomicFile::writeDouble(double value) {
  char buf[32];
  auto r = std::to_chars(buf, buf + sizeof buf, value);
  write(buf, size_t(r.ptr - buf));
}

Status AtomicFile::commit() {
  if (!file_) return Status(StatusCode::kInternal, path_ + ": commit without open");
  flushBuffer();
  if (!failed_ && std::fflush(file_) != 0) {
    failed_ = true;
    saved_errno_ = errno;
  }
  if (!failed_ && ::fsync(fileno(file_)) != 0) {
    failed_ = true;
    saved_errno_ = errno;
  }
  if (std::fclose(file_) != 0 && !failed_) {
    failed_ = true;
    saved_errno_ = errno;
  }
  file_ = nullptr;
  if (failed_) {
    ::unlink(temp_path_.c_str());
    temp_path_.clear();
    return Status(StatusCode::kIoError, path_ + ": write failed: " + errnoText(saved_errno_));
  }
  if (::rename(temp_path_.c_str(), path_.c_str()) != 0) {
    int err = errno;
    ::unlink(temp_path_.c_str());
    temp_path_.clear();
    return Status(StatusCode::kIoError, path_ + ": cannot rename temporary file: " + errnoText(err));
  }
  temp_path_.clear();
  return Status::ok();
}

void AtomicFile::abandon() {
  if (file_) {
    std::fclose(file_);
    file_ = nullptr;
  }
  if (!temp_path_.empty()) {
    ::unlink(temp_path_.c_str());
    temp_path_.clear();
  }
  buffer_.clear();
}

Status writeFileAtomic(const std::string& path, const void* data, size_t size) {
  AtomicFile file;
  TETLOD_RETURN_IF_ERROR(file.open(path));
  file.write(data, size);
  return file.commit();
}

void writeCoords(AtomicFile& file, const float* p) {
  file.writeFloat(p[0]);
  file.write(" ");
  file.writeFloat(p[1]);
  file.write(" ");
  file.writeFloat(p[2]);
}

}  // namespace tetlod::io::detail
