// Small helpers over GDAL's XML parser (cpl_minixml) for the orientation formats of other tools:
// InputErrors name the file and the element.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include <cpl_minixml.h>

namespace dimkit::io {

struct XmlDeleter {
  void operator()(CPLXMLNode* n) const { CPLDestroyXMLNode(n); }
};
using Xml = std::unique_ptr<CPLXMLNode, XmlDeleter>;

Xml ParseXml(const std::string& path);
// The first element named `name` at or below `node` and its siblings (depth first), or null.
const CPLXMLNode* Find(const CPLXMLNode* node, const char* name);
// The first direct child element of `parent` named `name`, or null; all of them.
const CPLXMLNode* Child(const CPLXMLNode* parent, const char* name);
std::vector<const CPLXMLNode*> ChildrenNamed(const CPLXMLNode* parent, const char* name);
// Child, for an element that may appear once: a second one is an InputError naming `file` and
// `where` (the first would be read and the other silently ignored).
const CPLXMLNode* OnlyChild(const CPLXMLNode* parent, const char* name, const std::string& file,
                            const std::string& where);
// An element's text ("" when none).
std::string Text(const CPLXMLNode* n);
// An attribute's value, or `fallback`.
std::string Attribute(const CPLXMLNode* n, const char* name, const std::string& fallback = "");
// The numbers of an element's text (`want` of them unless 0); `what` names the field.
std::vector<double> Numbers(const CPLXMLNode* n, const std::string& file, const char* what, size_t want);
const CPLXMLNode* Require(const CPLXMLNode* root, const char* name, const std::string& file);
// One number from each direct child named `name`.
std::vector<double> Children(const CPLXMLNode* parent, const char* name, const std::string& file);

}  // namespace dimkit::io
