#include "vtkFaceLinkedXMLUnstructuredGridReader.h"

#include "vtkObjectFactory.h"
#include "vtkXMLDataParser.h"

// expat.h of older libexpat1-dev does not declare the function, and an
// expat without it must still load this library: a weak reference of our
// own, null where the running libexpat lacks the symbol.
extern "C" unsigned char XML_SetReparseDeferralEnabled(void* parser, unsigned char enabled)
  __attribute__((weak));

namespace
{
// vtkXMLDataParser whose expat parser never defers reparsing (see the
// reader's class comment).
class vtkFaceLinkedXMLDataParser : public vtkXMLDataParser
{
public:
  static vtkFaceLinkedXMLDataParser* New();
  vtkTypeMacro(vtkFaceLinkedXMLDataParser, vtkXMLDataParser);

protected:
  // Every expat parser of a vtkXMLParser comes from CreateParser, whether
  // the parse is of a file, a stream or a string.
  int CreateParser() override
  {
    const int ok = this->Superclass::CreateParser();
    if (ok && this->Parser && XML_SetReparseDeferralEnabled)
    {
      XML_SetReparseDeferralEnabled(this->Parser, 0);
    }
    return ok;
  }
};
vtkStandardNewMacro(vtkFaceLinkedXMLDataParser);
} // namespace

vtkStandardNewMacro(vtkFaceLinkedXMLUnstructuredGridReader);

bool vtkFaceLinkedXMLUnstructuredGridReader::ExpatHasReparseDeferral()
{
  return XML_SetReparseDeferralEnabled != nullptr;
}

void vtkFaceLinkedXMLUnstructuredGridReader::CreateXMLParser()
{
  if (this->XMLParser)
  {
    this->DestroyXMLParser();
  }
  this->XMLParser = vtkFaceLinkedXMLDataParser::New();
}
