#pragma once
// The reference's `*.pkl.npy` files: what `np.save(path, {"name": array, ...})` writes for a
// dict of NumPy arrays, and `np.load(path, allow_pickle=True).item()` reads back (CenterPoint's
// and BEVFusion's MVP loaders read virtual points this way).
//
// Layout (NumPy 1.24, numpy/lib/format.py write_array): a .npy version-1.0 header for a 0-d
// object array, {'descr': '|O', 'fortran_order': False, 'shape': (), }, then
// pickle.dump(array, protocol=3) of that 0-d object array, whose one element is the dict. Each
// value is an ndarray pickled by its __reduce__: numpy.core.multiarray._reconstruct(ndarray,
// (0,), b'b') followed by BUILD with the state (1, shape, dtype, False, raw C-order bytes), and
// each dtype by numpy.dtype('f4', False, True) followed by BUILD with (3, '<', None, None, None,
// -1, -1, flags). The writer reproduces the pickler's memo exactly (which objects CPython shares
// and therefore pickles once: the two globals, b'b', the dtype class, the one-character byte
// order strings, each dtype and the empty bytes object), so its output is byte-identical to
// np.save of arrays with NumPy's built-in dtypes (tests/test_npy_dict.cpp checks it against
// NumPy itself).
//
// The reader is a small pickle machine for exactly this structure, not a general unpickler: it
// accepts pickle protocols 3 and 4 (np.save has always used 3; protocol 2 spells bytes through
// _codecs.encode and protocol 5 through PickleBuffer, neither of which np.save writes) and only
// the three globals above (numpy.core or numpy._core), nothing that could run code. Values must be
// numeric arrays of the .npy element types (npy.hpp), little-endian, C order; keys must be strings.
// Anything else throws mvp::Error naming the file, the byte offset and what was found.
//
// All calls allocate; this is output code, not the per-sweep hot path.
#include <array>
#include <bit>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <memory>
#include <span>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "mvp/core/error.hpp"
#include "mvp/io/atomic_file.hpp"
#include "mvp/io/npy.hpp"

namespace mvp::io {

// One value of the dict: a C-order array of `dtype` with `bytes` raw little-endian bytes. The
// data is only referenced: it must outlive the write call.
struct NpyDictEntry {
  std::string name;
  NpyDtype dtype = NpyDtype::float32;
  std::vector<std::size_t> shape;
  const void* data = nullptr;
  std::size_t bytes = 0;
};

template <std::ranges::contiguous_range R>
requires NpyElement<std::ranges::range_value_t<R>> NpyDictEntry
npy_dict_entry(std::string name, std::vector<std::size_t> shape, const R& data) {
  using T = std::ranges::range_value_t<R>;
  std::size_t count = 0;
  if (!detail::npy_element_count(shape, count) || count != std::ranges::size(data))
    mvp::detail::fail("npy_dict_entry '", name, "': shape ", detail::npy_shape_repr(shape),
                      " does not hold the ", std::ranges::size(data), " elements given");
  return {std::move(name), NpyDtypeOf<T>::value, std::move(shape), std::ranges::data(data),
          std::ranges::size(data) * sizeof(T)};
}

namespace detail {

// Pickle opcodes (Lib/pickletools.py names).
namespace pk {
inline constexpr char PROTO = '\x80', FRAME = '\x95', STOP = '.', MARK = '(', GLOBAL = 'c',
                      STACK_GLOBAL = '\x93', BINPUT = 'q', LONG_BINPUT = 'r', MEMOIZE = '\x94',
                      BINGET = 'h', LONG_BINGET = 'j', BININT = 'J', BININT1 = 'K', BININT2 = 'M',
                      LONG1 = '\x8a', NONE = 'N', NEWTRUE = '\x88', NEWFALSE = '\x89',
                      SHORT_BINBYTES = 'C', BINBYTES = 'B', BINBYTES8 = '\x8e', BINUNICODE = 'X',
                      SHORT_BINUNICODE = '\x8c', BINUNICODE8 = '\x8d', EMPTY_TUPLE = ')',
                      TUPLE = 't', TUPLE1 = '\x85', TUPLE2 = '\x86', TUPLE3 = '\x87',
                      EMPTY_LIST = ']', APPEND = 'a', APPENDS = 'e', EMPTY_DICT = '}',
                      SETITEM = 's', SETITEMS = 'u', REDUCE = 'R', BUILD = 'b';
}  // namespace pk

// The protocol-3 opcode stream of CPython's C pickler for this structure, with its memo.
class NpyDictPickler {
 public:
  explicit NpyDictPickler(AtomicFile& out) : out_(out) {}

  void write(std::span<const NpyDictEntry> entries) {
    buf_ += pk::PROTO;
    buf_ += '\x03';
    // The 0-d object array holding the dict.
    reconstruct_call();
    buf_ += pk::MARK;
    integer(1);
    buf_ += pk::EMPTY_TUPLE;  // shape (): the empty tuple is never memoized
    dtype("O8", byte_order_object_, '|', 63);
    buf_ += pk::NEWFALSE;
    buf_ += pk::EMPTY_LIST;
    put();
    buf_ += pk::EMPTY_DICT;
    put();
    // The pickler's batch_dict_exact: one item is a SETITEM; more go in batches of MARK, up
    // to 1000 items, SETITEMS, repeated while a batch was full (so 1000 items end with an empty
    // batch).
    const auto item = [&](const NpyDictEntry& e) {
      unicode(e.name);
      put();
      array(e);
    };
    if (entries.size() == 1) {
      item(entries[0]);
      buf_ += pk::SETITEM;
    } else if (entries.size() > 1) {
      std::size_t next = 0, in_batch = 0;
      do {
        buf_ += pk::MARK;
        for (in_batch = 0; next < entries.size() && in_batch < 1000; ++in_batch)
          item(entries[next++]);
        buf_ += pk::SETITEMS;
      } while (in_batch == 1000);
    }
    buf_ += pk::APPEND;
    buf_ += pk::TUPLE;  // the 5-element state: MARK ... TUPLE
    put();
    buf_ += pk::BUILD;
    buf_ += pk::STOP;
    flush();
  }

 private:
  // _reconstruct(ndarray, (0,), b'b'), memoizing the shared objects on first use.
  void reconstruct_call() {
    global_ref(reconstruct_, "numpy.core.multiarray\n_reconstruct\n");
    global_ref(ndarray_, "numpy\nndarray\n");
    integer(0);
    buf_ += pk::TUPLE1;
    put();  // (0,) is a new tuple each time
    if (b_bytes_ < 0) {
      buf_ += pk::SHORT_BINBYTES;
      buf_ += '\x01';
      buf_ += 'b';
      b_bytes_ = put();
    } else {
      get(b_bytes_);
    }
    buf_ += pk::TUPLE3;
    put();
    buf_ += pk::REDUCE;
    put();
  }

  void array(const NpyDictEntry& e) {
    reconstruct_call();
    buf_ += pk::MARK;
    integer(1);
    shape_tuple(e.shape);
    const NpyDtype t = e.dtype;
    const std::string_view descr = npy_descr(t);
    if (descr[0] == '<')
      dtype(descr.substr(1), byte_order_little_, '<', 0, &dtype_memo_[index(t)]);
    else
      dtype(descr.substr(1), byte_order_object_, '|', 0, &dtype_memo_[index(t)]);
    buf_ += pk::NEWFALSE;  // not Fortran order
    if (e.bytes <= 1) {
      // CPython shares the empty and the one-byte bytes objects: pickled once each.
      int& memo =
          e.bytes == 0 ? empty_bytes_ : byte_bytes_[*static_cast<const unsigned char*>(e.data)];
      if (memo < 0) {
        buf_ += pk::SHORT_BINBYTES;
        buf_ += static_cast<char>(e.bytes);
        if (e.bytes == 1) buf_ += *static_cast<const char*>(e.data);
        memo = put();
      } else {
        get(memo);
      }
    } else {
      if (e.bytes < 256) {
        buf_ += pk::SHORT_BINBYTES;
        buf_ += static_cast<char>(e.bytes);
      } else if (e.bytes <= 0xFFFFFFFFull) {
        buf_ += pk::BINBYTES;
        le32(static_cast<std::uint32_t>(e.bytes));
      } else {
        mvp::detail::fail(out_.target().string(), ": array '", e.name, "' has ", e.bytes,
                          " bytes; pickle protocol 3 (np.save) holds at most 4 GiB per array");
      }
      flush();
      out_.write(e.data, e.bytes);
      put();
    }
    buf_ += pk::TUPLE;
    put();
    buf_ += pk::BUILD;
  }

  // dtype(descr, False, True) with its BUILD state, or a reference to it once pickled.
  void dtype(std::string_view kind_size, int& byte_order_memo, char byte_order, int flags,
             int* memo = nullptr) {
    if (memo && *memo >= 0) {
      get(*memo);
      return;
    }
    global_ref(dtype_class_, "numpy\ndtype\n");
    unicode(kind_size);
    put();
    buf_ += pk::NEWFALSE;
    buf_ += pk::NEWTRUE;
    buf_ += pk::TUPLE3;
    put();
    buf_ += pk::REDUCE;
    const int self = put();
    if (memo) *memo = self;
    buf_ += pk::MARK;
    integer(3);
    if (byte_order_memo < 0) {
      unicode(std::string_view(&byte_order, 1));
      byte_order_memo = put();
    } else {
      get(byte_order_memo);
    }
    buf_ += pk::NONE;
    buf_ += pk::NONE;
    buf_ += pk::NONE;
    integer(-1);
    integer(-1);
    integer(flags);
    buf_ += pk::TUPLE;
    put();
    buf_ += pk::BUILD;
  }

  void shape_tuple(const std::vector<std::size_t>& shape) {
    if (shape.empty()) {
      buf_ += pk::EMPTY_TUPLE;
      return;
    }
    if (shape.size() > 3) buf_ += pk::MARK;
    for (const std::size_t d : shape) {
      if (d > static_cast<std::size_t>(std::numeric_limits<std::int64_t>::max()))
        mvp::detail::fail(out_.target().string(), ": dimension ", d, " too large");
      integer(static_cast<std::int64_t>(d));
    }
    switch (shape.size()) {
      case 1:
        buf_ += pk::TUPLE1;
        break;
      case 2:
        buf_ += pk::TUPLE2;
        break;
      case 3:
        buf_ += pk::TUPLE3;
        break;
      default:
        buf_ += pk::TUPLE;
    }
    put();
  }

  // save_long of protocol >= 2: the shortest of BININT1, BININT2, BININT, then LONG1.
  void integer(std::int64_t v) {
    if (v >= 0 && v <= 0xFF) {
      buf_ += pk::BININT1;
      buf_ += static_cast<char>(v);
    } else if (v >= 0 && v <= 0xFFFF) {
      buf_ += pk::BININT2;
      buf_ += static_cast<char>(v & 0xFF);
      buf_ += static_cast<char>(v >> 8);
    } else if (v >= -0x80000000LL && v <= 0x7FFFFFFFLL) {
      buf_ += pk::BININT;
      le32(static_cast<std::uint32_t>(static_cast<std::int32_t>(v)));
    } else {
      // Little-endian two's complement, as short as the sign allows.
      std::string bytes;
      auto u = static_cast<std::uint64_t>(v);
      for (int i = 0; i < 8; ++i, u >>= 8) bytes += static_cast<char>(u & 0xFF);
      while (bytes.size() > 1) {
        const auto last = static_cast<unsigned char>(bytes.back());
        const auto prev = static_cast<unsigned char>(bytes[bytes.size() - 2]);
        if ((last == 0x00 && !(prev & 0x80)) || (last == 0xFF && (prev & 0x80)))
          bytes.pop_back();
        else
          break;
      }
      buf_ += pk::LONG1;
      buf_ += static_cast<char>(bytes.size());
      buf_ += bytes;
    }
  }

  void unicode(std::string_view s) {
    buf_ += pk::BINUNICODE;
    le32(static_cast<std::uint32_t>(s.size()));
    buf_ += s;
  }

  void global_ref(int& memo, std::string_view module_and_name) {
    if (memo >= 0) {
      get(memo);
      return;
    }
    buf_ += pk::GLOBAL;
    buf_ += module_and_name;
    memo = put();
  }

  int put() {
    const int id = next_memo_++;
    if (id < 256) {
      buf_ += pk::BINPUT;
      buf_ += static_cast<char>(id);
    } else {
      buf_ += pk::LONG_BINPUT;
      le32(static_cast<std::uint32_t>(id));
    }
    return id;
  }

  void get(int id) {
    if (id < 256) {
      buf_ += pk::BINGET;
      buf_ += static_cast<char>(id);
    } else {
      buf_ += pk::LONG_BINGET;
      le32(static_cast<std::uint32_t>(id));
    }
  }

  void le32(std::uint32_t v) {
    for (int i = 0; i < 4; ++i) buf_ += static_cast<char>((v >> (8 * i)) & 0xFF);
  }

  void flush() {
    out_.write(buf_);
    buf_.clear();
  }

  static std::size_t index(NpyDtype t) { return static_cast<std::size_t>(t); }
  template <std::size_t N>
  static std::array<int, N> make_unset() {
    std::array<int, N> a;
    a.fill(-1);
    return a;
  }

  AtomicFile& out_;
  std::string buf_;
  int next_memo_ = 0;
  int reconstruct_ = -1, ndarray_ = -1, dtype_class_ = -1, b_bytes_ = -1, empty_bytes_ = -1;
  int byte_order_little_ = -1, byte_order_object_ = -1;
  int dtype_memo_[5] = {-1, -1, -1, -1, -1};             // per NpyDtype
  std::array<int, 256> byte_bytes_ = make_unset<256>();  // per value of one-byte data
};

}  // namespace detail

// Writes the dict (in the given key order) into an open output file.
inline void write_npy_dict(AtomicFile& out, std::span<const NpyDictEntry> entries) {
  for (std::size_t i = 0; i < entries.size(); ++i) {
    std::size_t count = 0;
    if (!detail::npy_element_count(entries[i].shape, count) ||
        count * npy_item_size(entries[i].dtype) != entries[i].bytes)
      mvp::detail::fail(out.target().string(), ": entry '", entries[i].name, "' has ",
                        entries[i].bytes, " bytes for shape ",
                        detail::npy_shape_repr(entries[i].shape));
    for (std::size_t j = 0; j < i; ++j)
      if (entries[j].name == entries[i].name)
        mvp::detail::fail(out.target().string(), ": key '", entries[i].name, "' given twice");
  }
  out.write(npy_header("|O", std::span<const std::size_t>()));
  detail::NpyDictPickler(out).write(entries);
}

// Writes `path` (atomically unless mode is direct).
inline void write_npy_dict(const std::filesystem::path& path, std::span<const NpyDictEntry> entries,
                           WriteMode mode = WriteMode::atomic) {
  AtomicFile out(path, mode);
  write_npy_dict(out, entries);
  out.commit();
}

// One array read back from a dict file.
struct NpyDictArray {
  std::string name;
  NpyDtype dtype = NpyDtype::float32;
  std::vector<std::size_t> shape;
  std::string data;  // raw little-endian C-order bytes

  std::size_t size() const {
    std::size_t n = 1;
    for (const std::size_t d : shape) n *= d;
    return n;
  }
  // The elements; T must match dtype exactly.
  template <NpyElement T>
  std::vector<T> values() const {
    if (NpyDtypeOf<T>::value != dtype)
      mvp::detail::fail("npy dict entry '", name, "': dtype ", npy_descr(dtype), ", not ",
                        npy_descr(NpyDtypeOf<T>::value));
    std::vector<T> v(size());
    if (!v.empty()) std::memcpy(v.data(), data.data(), v.size() * sizeof(T));
    return v;
  }
};

namespace detail {

// The restricted unpickler (see the file comment).
class NpyDictUnpickler {
 public:
  NpyDictUnpickler(std::string_view bytes, std::string source)
      : in_(bytes), source_(std::move(source)) {}

  std::vector<NpyDictArray> run() {
    for (;;) {
      const std::size_t at = pos_;
      const char op = byte("opcode");
      switch (op) {
        case pk::PROTO: {
          const int v = static_cast<unsigned char>(byte("protocol"));
          if (v < 3 || v > 4) fail(at, "pickle protocol ", v, " (need 3 or 4, as np.save writes)");
          break;
        }
        case pk::FRAME:
          (void)take(8, "frame length");  // frames only group opcodes
          break;
        case pk::STOP:
          return finish(at);
        case pk::MARK:
          marks_.push_back(stack_.size());
          break;
        case pk::GLOBAL: {
          const std::string module = line("GLOBAL module");
          const std::string name = line("GLOBAL name");
          push(global(at, module, name));
          break;
        }
        case pk::STACK_GLOBAL: {
          const Ref name = pop(at), module = pop(at);
          if (module->kind != Kind::string || name->kind != Kind::string)
            fail(at, "STACK_GLOBAL needs two strings");
          push(global(at, module->text, name->text));
          break;
        }
        case pk::BINPUT:
          memo_put(at, static_cast<unsigned char>(byte("memo index")));
          break;
        case pk::LONG_BINPUT:
          memo_put(at, le(4, "memo index"));
          break;
        case pk::MEMOIZE:
          memo_put(at, memo_.size());
          break;
        case pk::BINGET:
          push(memo_get(at, static_cast<unsigned char>(byte("memo index"))));
          break;
        case pk::LONG_BINGET:
          push(memo_get(at, le(4, "memo index")));
          break;
        case pk::BININT1:
          push(integer(static_cast<unsigned char>(byte("BININT1"))));
          break;
        case pk::BININT2:
          push(integer(static_cast<std::int64_t>(le(2, "BININT2"))));
          break;
        case pk::BININT:
          push(integer(static_cast<std::int32_t>(static_cast<std::uint32_t>(le(4, "BININT")))));
          break;
        case pk::LONG1: {
          const std::size_t n = static_cast<unsigned char>(byte("LONG1 length"));
          if (n > 8) fail(at, "LONG1 of ", n, " bytes (at most 64-bit integers)");
          const std::string_view b = take(n, "LONG1");
          std::uint64_t u = 0;
          for (std::size_t i = 0; i < n; ++i)
            u |= std::uint64_t{static_cast<unsigned char>(b[i])} << (8 * i);
          if (n > 0 && n < 8 && (static_cast<unsigned char>(b[n - 1]) & 0x80))
            u |= ~std::uint64_t{0} << (8 * n);  // sign-extend
          push(integer(static_cast<std::int64_t>(u)));
          break;
        }
        case pk::NONE:
          push(make(Kind::none));
          break;
        case pk::NEWTRUE:
        case pk::NEWFALSE: {
          Ref r = make(Kind::boolean);
          r->integer = op == pk::NEWTRUE;
          push(r);
          break;
        }
        case pk::SHORT_BINBYTES:
          push(text(Kind::bytes, static_cast<unsigned char>(byte("length"))));
          break;
        case pk::BINBYTES:
          push(text(Kind::bytes, le(4, "length")));
          break;
        case pk::BINBYTES8:
          push(text(Kind::bytes, le(8, "length")));
          break;
        case pk::SHORT_BINUNICODE:
          push(text(Kind::string, static_cast<unsigned char>(byte("length"))));
          break;
        case pk::BINUNICODE:
          push(text(Kind::string, le(4, "length")));
          break;
        case pk::BINUNICODE8:
          push(text(Kind::string, le(8, "length")));
          break;
        case pk::EMPTY_TUPLE:
          push(make(Kind::tuple));
          break;
        case pk::TUPLE1:
        case pk::TUPLE2:
        case pk::TUPLE3: {
          const std::size_t n = static_cast<std::size_t>(op - pk::TUPLE1) + 1;
          if (stack_.size() < n + floor()) fail(at, "tuple of ", n, " on a shorter stack");
          Ref t = make(Kind::tuple);
          t->items.assign(stack_.end() - static_cast<std::ptrdiff_t>(n), stack_.end());
          stack_.resize(stack_.size() - n);
          push(t);
          break;
        }
        case pk::TUPLE: {
          Ref t = make(Kind::tuple);
          t->items = pop_mark(at);
          push(t);
          break;
        }
        case pk::EMPTY_LIST:
          push(make(Kind::list));
          break;
        case pk::EMPTY_DICT:
          push(make(Kind::dict));
          break;
        case pk::APPEND: {
          const Ref v = pop(at);
          top(at, Kind::list)->items.push_back(v);
          break;
        }
        case pk::APPENDS: {
          std::vector<Ref> items = pop_mark(at);
          Ref list = top(at, Kind::list);
          list->items.insert(list->items.end(), items.begin(), items.end());
          break;
        }
        case pk::SETITEM: {
          const Ref v = pop(at), k = pop(at);
          set_item(at, top(at, Kind::dict), k, v);
          break;
        }
        case pk::SETITEMS: {
          std::vector<Ref> items = pop_mark(at);
          if (items.size() % 2 != 0) fail(at, "SETITEMS with an odd number of items");
          Ref dict = top(at, Kind::dict);
          for (std::size_t i = 0; i < items.size(); i += 2)
            set_item(at, dict, items[i], items[i + 1]);
          break;
        }
        case pk::REDUCE: {
          const Ref args = pop(at), callable = pop(at);
          push(reduce(at, callable, args));
          break;
        }
        case pk::BUILD: {
          const Ref state = pop(at);
          build(at, top(at), state);
          break;
        }
        default:
          fail(at, "unsupported pickle opcode 0x", hex(static_cast<unsigned char>(op)),
               " (this reader takes only NumPy's dict-of-arrays files)");
      }
    }
  }

 private:
  enum class Kind {
    none,
    boolean,
    integer,
    string,
    bytes,
    tuple,
    list,
    dict,
    global,
    dtype,
    array
  };
  struct Value;
  using Ref = std::shared_ptr<Value>;
  struct Value {
    Kind kind = Kind::none;
    std::int64_t integer = 0;
    std::string text;                // string, bytes; global: "reconstruct", "ndarray", "dtype"
    std::vector<Ref> items;          // tuple, list; dict: key, value, key, value, ...
    std::string descr;               // dtype: "f4", "O8", ...; its byte order after BUILD
    char byte_order = '=';           // dtype
    bool built = false;              // dtype, array
    Ref dtype;                       // array
    std::vector<std::size_t> shape;  // array
    std::string data;                // array: raw bytes (numeric)
    std::vector<Ref> objects;        // array: elements (object dtype)
  };

  template <class... Parts>
  [[noreturn]] void fail(std::size_t at, Parts&&... parts) const {
    mvp::detail::fail(source_, ": pickle at byte ", at, ": ", std::forward<Parts>(parts)...);
  }
  static std::string hex(unsigned v) {
    static constexpr char digits[] = "0123456789abcdef";
    return {digits[v >> 4], digits[v & 15]};
  }

  char byte(const char* what) {
    if (pos_ >= in_.size()) fail(pos_, "file ends inside ", what);
    return in_[pos_++];
  }
  std::string_view take(std::size_t n, const char* what) {
    if (n > in_.size() - pos_) fail(pos_, "file ends inside ", what, " (", n, " bytes needed)");
    const std::string_view s = in_.substr(pos_, n);
    pos_ += n;
    return s;
  }
  std::size_t le(std::size_t n, const char* what) {
    const std::string_view b = take(n, what);
    std::uint64_t v = 0;
    for (std::size_t i = 0; i < n; ++i)
      v |= std::uint64_t{static_cast<unsigned char>(b[i])} << (8 * i);
    return static_cast<std::size_t>(v);
  }
  std::string line(const char* what) {
    const std::size_t end = in_.find('\n', pos_);
    if (end == std::string_view::npos || end - pos_ > 256) fail(pos_, "unterminated ", what);
    std::string s(in_.substr(pos_, end - pos_));
    pos_ = end + 1;
    return s;
  }

  static Ref make(Kind k) {
    Ref r = std::make_shared<Value>();
    r->kind = k;
    return r;
  }
  static Ref integer(std::int64_t v) {
    Ref r = make(Kind::integer);
    r->integer = v;
    return r;
  }
  Ref text(Kind k, std::size_t n) {
    Ref r = make(k);
    r->text = std::string(take(n, k == Kind::bytes ? "bytes" : "string"));
    return r;
  }

  std::size_t floor() const { return marks_.empty() ? 0 : marks_.back(); }
  void push(Ref r) {
    if (stack_.size() > 100000) fail(pos_, "stack too deep");
    stack_.push_back(std::move(r));
  }
  Ref pop(std::size_t at) {
    if (stack_.size() <= floor()) fail(at, "stack underflow");
    Ref r = std::move(stack_.back());
    stack_.pop_back();
    return r;
  }
  Ref top(std::size_t at) {
    if (stack_.size() <= floor()) fail(at, "stack underflow");
    return stack_.back();
  }
  Ref top(std::size_t at, Kind k) {
    Ref r = top(at);
    if (r->kind != k) fail(at, "unexpected object type on the stack");
    return r;
  }
  std::vector<Ref> pop_mark(std::size_t at) {
    if (marks_.empty()) fail(at, "no MARK on the stack");
    const std::size_t m = marks_.back();
    marks_.pop_back();
    std::vector<Ref> items(stack_.begin() + static_cast<std::ptrdiff_t>(m), stack_.end());
    stack_.resize(m);
    return items;
  }
  void memo_put(std::size_t at, std::size_t index) {
    if (index > 1000000) fail(at, "memo index ", index, " too large");
    if (memo_.size() <= index) memo_.resize(index + 1);
    memo_[index] = top(at);
  }
  Ref memo_get(std::size_t at, std::size_t index) {
    if (index >= memo_.size() || !memo_[index]) fail(at, "memo index ", index, " was never set");
    return memo_[index];
  }

  Ref global(std::size_t at, const std::string& module, const std::string& name) {
    const bool core = module == "numpy.core.multiarray" || module == "numpy._core.multiarray";
    Ref r = make(Kind::global);
    if (core && name == "_reconstruct")
      r->text = "reconstruct";
    else if (module == "numpy" && (name == "ndarray" || name == "dtype"))
      r->text = name;
    else
      fail(at, "pickle global '", module, ".", name,
           "' is not allowed (only numpy's _reconstruct, ndarray and dtype)");
    return r;
  }

  Ref reduce(std::size_t at, const Ref& callable, const Ref& args) {
    if (callable->kind != Kind::global || args->kind != Kind::tuple)
      fail(at, "REDUCE of something other than an allowed global");
    if (callable->text == "reconstruct") {
      if (args->items.size() != 3 || args->items[0]->kind != Kind::global ||
          args->items[0]->text != "ndarray")
        fail(at, "_reconstruct of something other than numpy.ndarray");
      return make(Kind::array);
    }
    if (callable->text == "dtype") {
      if (args->items.empty() || args->items[0]->kind != Kind::string)
        fail(at, "numpy.dtype without a type string");
      Ref d = make(Kind::dtype);
      d->descr = args->items[0]->text;
      return d;
    }
    fail(at, "numpy.ndarray cannot be called directly");
  }

  void build(std::size_t at, const Ref& obj, const Ref& state) {
    if (obj->built) fail(at, "object built twice");
    if (state->kind != Kind::tuple) fail(at, "BUILD state is not a tuple");
    const std::vector<Ref>& s = state->items;
    if (obj->kind == Kind::dtype) {
      // (version, byteorder, subarray, names, fields, elsize, alignment, flags[, metadata])
      if (s.size() < 8 || s[1]->kind != Kind::string || s[1]->text.size() != 1 ||
          s[2]->kind != Kind::none || s[3]->kind != Kind::none || s[4]->kind != Kind::none)
        fail(at, "dtype '", obj->descr, "' with an unsupported state (structured or subarray?)");
      obj->byte_order = s[1]->text[0];
      obj->built = true;
      return;
    }
    if (obj->kind != Kind::array) fail(at, "BUILD of an unsupported object");
    // (version, shape, dtype, is_fortran, data)
    if (s.size() != 5 || s[1]->kind != Kind::tuple || s[2]->kind != Kind::dtype ||
        s[3]->kind != Kind::boolean)
      fail(at, "ndarray state is not (version, shape, dtype, fortran, data)");
    if (s[3]->integer) fail(at, "Fortran-order arrays are not supported");
    for (const Ref& d : s[1]->items) {
      if (d->kind != Kind::integer || d->integer < 0) fail(at, "ndarray shape is not integers");
      obj->shape.push_back(static_cast<std::size_t>(d->integer));
    }
    obj->dtype = s[2];
    if (s[4]->kind == Kind::bytes)
      obj->data = s[4]->text;
    else if (s[4]->kind == Kind::list)
      obj->objects = s[4]->items;
    else
      fail(at, "ndarray data is neither bytes nor a list");
    obj->built = true;
  }

  void set_item(std::size_t at, const Ref& dict, const Ref& key, const Ref& value) {
    if (key->kind != Kind::string) fail(at, "dict key is not a string");
    for (std::size_t i = 0; i < dict->items.size(); i += 2)
      if (dict->items[i]->text == key->text) fail(at, "dict key '", key->text, "' given twice");
    dict->items.push_back(key);
    dict->items.push_back(value);
  }

  static bool numeric_dtype(const Value& d, NpyDtype& out) {
    if (d.byte_order != '<' && d.byte_order != '|' && d.byte_order != '=') return false;
    for (const NpyDtype t :
         {NpyDtype::float32, NpyDtype::float64, NpyDtype::int32, NpyDtype::int64, NpyDtype::uint8})
      if (npy_descr(t).substr(1) == d.descr) {
        out = t;
        return true;
      }
    return false;
  }

  std::vector<NpyDictArray> finish(std::size_t at) {
    if (stack_.size() != 1 || !marks_.empty())
      fail(at, "STOP with ", stack_.size(), " objects on the stack");
    const Ref root = stack_.back();
    if (root->kind != Kind::array || !root->built || !root->dtype || root->dtype->descr != "O8" ||
        !root->shape.empty() || root->objects.size() != 1 || root->objects[0]->kind != Kind::dict)
      fail(at, "the pickled object is not a 0-d object array holding a dict");
    std::vector<NpyDictArray> out;
    const std::vector<Ref>& items = root->objects[0]->items;
    for (std::size_t i = 0; i < items.size(); i += 2) {
      const std::string& key = items[i]->text;
      const Value& a = *items[i + 1];
      if (a.kind != Kind::array || !a.built)
        fail(at, "dict value '", key, "' is not a NumPy array");
      NpyDictArray e;
      e.name = key;
      if (!numeric_dtype(*a.dtype, e.dtype) || !a.objects.empty())
        fail(at, "dict value '", key, "' has dtype ", a.dtype->byte_order, a.dtype->descr,
             " (need <f4, <f8, <i4, <i8 or |u1)");
      e.shape = a.shape;
      std::size_t count = 0;
      if (!npy_element_count(e.shape, count) ||
          count > std::numeric_limits<std::size_t>::max() / npy_item_size(e.dtype) ||
          count * npy_item_size(e.dtype) != a.data.size())
        fail(at, "dict value '", key, "': shape ", npy_shape_repr(e.shape), " of ",
             npy_descr(e.dtype), " needs a different byte count than the ", a.data.size(),
             " stored");
      e.data = a.data;
      out.push_back(std::move(e));
    }
    if (pos_ != in_.size()) fail(pos_, in_.size() - pos_, " bytes after STOP");
    return out;
  }

  std::string_view in_;
  std::string source_;
  std::size_t pos_ = 0;
  std::vector<Ref> stack_;
  std::vector<std::size_t> marks_;
  std::vector<Ref> memo_;
};

}  // namespace detail

// Parses a whole dict file; `source` names it in errors.
inline std::vector<NpyDictArray> parse_npy_dict(std::string_view bytes, const std::string& source) {
  if (bytes.size() < 10 || bytes.substr(0, 6) != detail::npy_magic)
    mvp::detail::fail(source, ": npy magic: not a .npy file (expected \\x93NUMPY)");
  const int major = static_cast<unsigned char>(bytes[6]);
  const std::size_t len_bytes = major == 1 ? 2 : 4;
  if ((major < 1 || major > 3) || bytes[7] != 0 || bytes.size() < 8 + len_bytes)
    mvp::detail::fail(source, ": npy version ", major, ".", int(bytes[7]), " is not supported");
  std::size_t header_len = 0;
  for (std::size_t i = 0; i < len_bytes; ++i)
    header_len |= std::size_t{static_cast<unsigned char>(bytes[8 + i])} << (8 * i);
  const std::size_t data_offset = 8 + len_bytes + header_len;
  if (data_offset > bytes.size())
    mvp::detail::fail(source, ": npy header length ", header_len, " exceeds the file");
  std::string_view dict = bytes.substr(8 + len_bytes, header_len);
  while (!dict.empty() && (dict.back() == ' ' || dict.back() == '\n')) dict.remove_suffix(1);
  if (dict != "{'descr': '|O', 'fortran_order': False, 'shape': (), }")
    mvp::detail::fail(source, ": npy header '", dict,
                      "' is not that of a pickled 0-d object array (np.save of a dict)");
  return detail::NpyDictUnpickler(bytes.substr(data_offset), source).run();
}

inline std::vector<NpyDictArray> read_npy_dict(const std::filesystem::path& path) {
  const std::string bytes = read_file(path, FileLimits::npy, ".pkl.npy file");
  return parse_npy_dict(bytes, path.string());
}

}  // namespace mvp::io
