/**
 * @class   vtkFaceLinkedXMLUnstructuredGridReader
 * @brief   vtkXMLUnstructuredGridReader that reads appended data with
 *          current libexpat (Debian 12 after 2.5.0-1+deb12u2, expat >= 2.6)
 *
 * libexpat's fix for CVE-2023-52425 ("reparse deferral") holds back tokens
 * that end a buffer until more input arrives. VTK 9.2's XML readers feed the
 * file in 4 KiB chunks and stop at the <AppendedData> element, whose start
 * the deferring parser has then not reported yet: the binary data that
 * follows is parsed as XML ("not well-formed (invalid token)") and the
 * reader returns no cells. Appended data is the default of VTK's and
 * ParaView's writers, so this hits most users' .vtu files.
 *
 * This reader is vtkXMLUnstructuredGridReader with one change: its XML
 * parser switches reparse deferral off (XML_SetReparseDeferralEnabled) on
 * every expat parser it creates. With an expat that has no such function
 * (older ones, which do not defer) it is exactly the VTK reader.
 *
 * There is no .pvtu twin: VTK 9.2's vtkXMLPUnstructuredGridReader keeps the
 * FaceLocations of one piece for the cells of all pieces, which breaks
 * polyhedra whatever the parser. facelinked.read_mesh reads each piece with
 * this reader and appends them instead.
 *
 * @warning Reparse deferral protects against a denial of service by files
 * with huge tokens (quadratic parsing time). Switching it off restores the
 * behaviour of expat before that fix, which VTK 9.2 was written for.
 *
 * @sa vtkXMLUnstructuredGridReader
 */
#ifndef vtkFaceLinkedXMLUnstructuredGridReader_h
#define vtkFaceLinkedXMLUnstructuredGridReader_h

#include "FaceLinkedVTKModule.h" // for export macro
#include "vtkXMLUnstructuredGridReader.h"

class FACELINKEDVTK_EXPORT vtkFaceLinkedXMLUnstructuredGridReader
  : public vtkXMLUnstructuredGridReader
{
public:
  static vtkFaceLinkedXMLUnstructuredGridReader* New();
  vtkTypeMacro(vtkFaceLinkedXMLUnstructuredGridReader, vtkXMLUnstructuredGridReader);

  /**
   * Whether the running libexpat can switch reparse deferral off (false
   * with expat older than the CVE-2023-52425 fix, which needs no switch).
   */
  static bool ExpatHasReparseDeferral();

protected:
  vtkFaceLinkedXMLUnstructuredGridReader() = default;
  ~vtkFaceLinkedXMLUnstructuredGridReader() override = default;

  void CreateXMLParser() override;

private:
  vtkFaceLinkedXMLUnstructuredGridReader(const vtkFaceLinkedXMLUnstructuredGridReader&) = delete;
  void operator=(const vtkFaceLinkedXMLUnstructuredGridReader&) = delete;
};

#endif
