#include "io/xml.h"

#include <sstream>

#include <cpl_error.h>

#include "core/error.h"

namespace dimkit::io {

Xml ParseXml(const std::string& path) {
  CPLErrorReset();
  CPLPushErrorHandler(CPLQuietErrorHandler);
  Xml x(CPLParseXMLFile(path.c_str()));
  CPLPopErrorHandler();
  DIMKIT_REQUIRE(x != nullptr, path, ": not readable XML (", CPLGetLastErrorMsg(), ")");
  return x;
}

// The first element named `name` at or below `node` (depth first), or null.
const CPLXMLNode* Find(const CPLXMLNode* node, const char* name) {
  for (const CPLXMLNode* c = node; c; c = c->psNext) {
    if (c->eType != CXT_Element) continue;
    if (std::string(c->pszValue) == name) return c;
    if (const CPLXMLNode* f = Find(c->psChild, name)) return f;
  }
  return nullptr;
}

std::string Text(const CPLXMLNode* n) {
  const char* v = CPLGetXMLValue(const_cast<CPLXMLNode*>(n), nullptr, "");
  return v ? v : "";
}

std::vector<double> Numbers(const CPLXMLNode* n, const std::string& file, const char* what, size_t want) {
  std::istringstream s(Text(n));
  std::vector<double> v;
  double x;
  while (s >> x) v.push_back(x);
  DIMKIT_REQUIRE(s.eof() && (want == 0 || v.size() == want), file, ": field '", what, "': expected ", want,
                 " number(s), got '", Text(n), "'");
  return v;
}

const CPLXMLNode* Require(const CPLXMLNode* root, const char* name, const std::string& file) {
  const CPLXMLNode* n = Find(root, name);
  DIMKIT_REQUIRE(n != nullptr, file, ": no <", name, "> element");
  return n;
}

std::vector<double> Children(const CPLXMLNode* parent, const char* name, const std::string& file) {
  std::vector<double> v;
  for (const CPLXMLNode* c = parent->psChild; c; c = c->psNext)
    if (c->eType == CXT_Element && std::string(c->pszValue) == name) v.push_back(Numbers(c, file, name, 1)[0]);
  return v;
}

const CPLXMLNode* Child(const CPLXMLNode* parent, const char* name) {
  for (const CPLXMLNode* c = parent ? parent->psChild : nullptr; c; c = c->psNext)
    if (c->eType == CXT_Element && std::string(c->pszValue) == name) return c;
  return nullptr;
}

const CPLXMLNode* OnlyChild(const CPLXMLNode* parent, const char* name, const std::string& file,
                            const std::string& where) {
  const CPLXMLNode* first = Child(parent, name);
  for (const CPLXMLNode* c = first ? first->psNext : nullptr; c; c = c->psNext)
    DIMKIT_REQUIRE(!(c->eType == CXT_Element && std::string(c->pszValue) == name), file, ": ", where, " has two <",
                   name, "> elements (one is expected; which would be meant?)");
  return first;
}

std::vector<const CPLXMLNode*> ChildrenNamed(const CPLXMLNode* parent, const char* name) {
  std::vector<const CPLXMLNode*> out;
  for (const CPLXMLNode* c = parent ? parent->psChild : nullptr; c; c = c->psNext)
    if (c->eType == CXT_Element && std::string(c->pszValue) == name) out.push_back(c);
  return out;
}

std::string Attribute(const CPLXMLNode* n, const char* name, const std::string& fallback) {
  const char* v = CPLGetXMLValue(const_cast<CPLXMLNode*>(n), name, nullptr);
  return v ? v : fallback;
}

}  // namespace dimkit::io
