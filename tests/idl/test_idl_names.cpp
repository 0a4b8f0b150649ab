// Every name declared in idl/ev4wd.idl (module, struct, field, enum, enumerator, const) is checked against the
// macros and reserved names of ISO C, POSIX and glibc and the C / C++ keywords (reserved-names.txt, each block
// with its source): an IDL generator that does not prefix the names (fastddsgen) emits them as they are, and a
// clash breaks the generated code (the POSIX macro CLOCK_REALTIME did).
#include <gtest/gtest.h>

#include <cctype>
#include <fstream>
#include <regex>
#include <sstream>
#include <string>
#include <vector>

namespace {

struct Declared {
  std::string name;
  std::string kind;  ///< module, struct, field, enum, enumerator, const
  int line = 0;
};

struct Reserved {
  std::string pattern;  ///< as written in the list
  std::string source;   ///< the `## ` line above it
  std::regex regex;
};

std::string read_file(const std::string& path) {
  std::ifstream f(path);
  if (!f) {
    throw std::runtime_error(path + ": cannot open");
  }
  std::stringstream ss;
  ss << f.rdbuf();
  return ss.str();
}

struct Token {
  std::string text;  ///< an identifier, or one punctuation character
  int line = 0;
  bool annotation = false;  ///< an identifier right after '@'
};

/// IDL tokens without comments, preprocessor lines and literals' contents.
std::vector<Token> tokenize(const std::string& idl) {
  std::vector<Token> out;
  int line = 1;
  bool after_at = false;
  for (std::size_t i = 0; i < idl.size();) {
    const char c = idl[i];
    if (c == '\n') {
      ++line;
      ++i;
    } else if (idl.compare(i, 2, "//") == 0 || (c == '#' && (i == 0 || idl[i - 1] == '\n'))) {
      i = idl.find('\n', i);
      i = i == std::string::npos ? idl.size() : i;
    } else if (idl.compare(i, 2, "/*") == 0) {
      const std::size_t end = idl.find("*/", i + 2);
      const std::size_t stop = end == std::string::npos ? idl.size() : end + 2;
      for (; i < stop; ++i) {
        line += idl[i] == '\n' ? 1 : 0;
      }
    } else if (c == '"' || c == '\'') {
      const std::size_t end = idl.find(c, i + 1);
      i = end == std::string::npos ? idl.size() : end + 1;
    } else if (std::isalpha(static_cast<unsigned char>(c)) != 0 || c == '_') {
      std::size_t j = i;
      while (j < idl.size() && (std::isalnum(static_cast<unsigned char>(idl[j])) != 0 || idl[j] == '_')) {
        ++j;
      }
      out.push_back(Token{idl.substr(i, j - i), line, after_at});
      after_at = false;
      i = j;
    } else if (std::isdigit(static_cast<unsigned char>(c)) != 0) {
      while (i < idl.size() && (std::isalnum(static_cast<unsigned char>(idl[i])) != 0 || idl[i] == '.')) {
        ++i;
      }
      out.push_back(Token{"0", line, false});
    } else if (std::isspace(static_cast<unsigned char>(c)) != 0) {
      ++i;
    } else {
      after_at = c == '@';
      out.push_back(Token{std::string(1, c), line, false});
      ++i;
    }
  }
  return out;
}

bool is_identifier(const Token& t) {
  return !t.annotation && (std::isalpha(static_cast<unsigned char>(t.text[0])) != 0 || t.text[0] == '_');
}

/// The names an IDL file declares, with their kind. Type names used in declarations (long, CommandMode) are not
/// declarations; annotations (@key, @final) and their arguments are skipped.
std::vector<Declared> declared_names(const std::string& idl) {
  const std::vector<Token> tokens = tokenize(idl);
  std::vector<Declared> out;
  std::vector<std::string> scopes;  // "module", "struct", "enum" for each open brace
  std::string pending_scope;        // the kind of the next '{'
  for (std::size_t i = 0; i < tokens.size(); ++i) {
    const Token& t = tokens[i];
    if (t.annotation) {
      if (i + 1 < tokens.size() && tokens[i + 1].text == "(") {  // @annotation(args): skip the arguments
        while (i < tokens.size() && tokens[i].text != ")") {
          ++i;
        }
      }
      continue;
    }
    if (t.text == "{") {
      scopes.push_back(pending_scope);
      pending_scope.clear();
      continue;
    }
    if (t.text == "}") {
      if (!scopes.empty()) {
        scopes.pop_back();
      }
      continue;
    }
    if ((t.text == "module" || t.text == "struct" || t.text == "enum" || t.text == "union") && i + 1 < tokens.size() &&
        is_identifier(tokens[i + 1])) {
      out.push_back(Declared{tokens[i + 1].text, t.text, tokens[i + 1].line});
      pending_scope = t.text;
      ++i;
      continue;
    }
    const std::string scope = scopes.empty() ? "" : scopes.back();
    if (scope == "enum" && is_identifier(t)) {
      out.push_back(Declared{t.text, "enumerator", t.line});
      continue;
    }
    if (!is_identifier(t) || i + 1 >= tokens.size()) {
      continue;
    }
    const std::string& next = tokens[i + 1].text;
    if (next == "=" && t.text != "const") {  // const <type> NAME = value;
      out.push_back(Declared{t.text, "const", t.line});
    } else if (scope == "struct" || scope == "union") {
      if (next == ";" || next == "[" || next == ",") {  // <type> name; / name[4]; / a, b;
        out.push_back(Declared{t.text, "field", t.line});
      }
    } else if (t.text == "typedef") {
      std::size_t j = i + 1;
      while (j + 1 < tokens.size() && tokens[j + 1].text != ";" && tokens[j + 1].text != "[") {
        ++j;
      }
      out.push_back(Declared{tokens[j].text, "typedef", tokens[j].line});
      i = j;
    }
  }
  return out;
}

/// The glob (`*`, `[...]`) as a regex over the whole name.
std::regex glob_regex(const std::string& glob) {
  std::string re;
  for (const char c : glob) {
    re += c == '*' ? std::string(".*") : std::string(1, c);
  }
  return std::regex(re);
}

std::vector<Reserved> reserved_names(const std::string& text) {
  std::vector<Reserved> out;
  std::istringstream in(text);
  std::string line;
  std::string source;
  while (std::getline(in, line)) {
    if (line.rfind("## ", 0) == 0) {
      source = line.substr(3);
    } else if (!line.empty() && line[0] != '#') {
      out.push_back(Reserved{line, source, glob_regex(line)});
    }
  }
  return out;
}

/// "file:line: kind NAME matches PATTERN (source)" for every clash.
std::vector<std::string> clashes(const std::string& idl, const std::string& file, const std::vector<Reserved>& list) {
  std::vector<std::string> out;
  for (const Declared& d : declared_names(idl)) {
    for (const Reserved& r : list) {
      if (std::regex_match(d.name, r.regex)) {
        out.push_back(file + ":" + std::to_string(d.line) + ": " + d.kind + " " + d.name + " matches " + r.pattern +
                      " (" + r.source + ")");
      }
    }
  }
  return out;
}

const std::string kList = std::string(EV4WD_SOURCE_DIR) + "/tests/idl/reserved-names.txt";
const std::string kIdl = std::string(EV4WD_SOURCE_DIR) + "/idl/ev4wd.idl";

TEST(IdlNames, NoDeclaredNameIsASystemMacroOrAKeyword) {
  const std::vector<Reserved> list = reserved_names(read_file(kList));
  ASSERT_GT(list.size(), 100U);
  const std::string idl = read_file(kIdl);
  ASSERT_GT(declared_names(idl).size(), 100U);  // the parse found the declarations
  for (const std::string& c : clashes(idl, "idl/ev4wd.idl", list)) {
    ADD_FAILURE() << c;
  }
}

TEST(IdlNames, TheParserFindsEveryKindOfDeclaration) {
  const std::string idl =
      "// c\nmodule m {\n  const unsigned short N_MAX = 4;\n  enum E { A, /* x */ B };\n"
      "  @final\n  struct S {\n    @key unsigned short wheel;\n    double fz_n[4];\n    E mode;\n  };\n};\n";
  std::vector<std::string> got;
  for (const Declared& d : declared_names(idl)) {
    got.push_back(d.kind + " " + d.name + ":" + std::to_string(d.line));
  }
  const std::vector<std::string> want{"module m:2", "const N_MAX:3", "enum E:4",     "enumerator A:4", "enumerator B:4",
                                      "struct S:6", "field wheel:7", "field fz_n:8", "field mode:9"};
  EXPECT_EQ(got, want);
}

TEST(IdlNames, TheClashThatBrokeFastddsgenIsCaught) {
  const std::vector<Reserved> list = reserved_names(read_file(kList));
  const std::string idl =
      "module ev4wd {\n  enum ClockMode { CLOCK_LOCKSTEP, CLOCK_REALTIME };\n  struct S { long errno; };\n};\n";
  const std::vector<std::string> c = clashes(idl, "x.idl", list);
  ASSERT_EQ(c.size(), 3U);
  EXPECT_EQ(c[0],
            "x.idl:2: enumerator CLOCK_LOCKSTEP matches CLOCK_* "
            "(POSIX.1-2017 XSH 2.2.2, The Name Space: prefixes and suffixes the headers reserve)");
  EXPECT_NE(c[1].find("enumerator CLOCK_REALTIME matches CLOCK_*"), std::string::npos);
  EXPECT_NE(c[2].find("x.idl:3: field errno matches errno"), std::string::npos);
}

}  // namespace
