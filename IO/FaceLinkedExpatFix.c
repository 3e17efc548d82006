/* FaceLinkedExpatFix.c: an LD_PRELOAD library that switches libexpat's
 * reparse deferral off on every parser created through XML_ParserCreate or
 * XML_ParserCreateNS, for programs FaceLinked cannot change from inside:
 * ParaView (paraview, pvbatch, pvserver, pvpython) built on VTK 9.2.
 *
 * Why: with libexpat carrying the CVE-2023-52425 fix (Debian 12 from
 * 2.5.0-1+deb12u2 on), VTK 9.2's XML readers read nothing from files with
 * appended data, the default of VTK's and ParaView's writers, and ParaView's
 * own data redistribution between MPI ranks (which moves grids as such XML)
 * fails on every rank but the first. vtkFaceLinkedXMLUnstructuredGridReader.h
 * explains the mechanism. FaceLinked's own readers fix it in-process; this
 * library fixes every XML reader of a process, ParaView's included. The
 * launchers installed with FaceLinked (facelinked-paraview, ...) preload it.
 *
 * An expat without XML_SetReparseDeferralEnabled does not defer, and the
 * wrappers then only forward. */
#define _GNU_SOURCE
#include <dlfcn.h>
#include <stddef.h>

typedef void* Parser;
typedef Parser (*CreateFn)(const char*);
typedef Parser (*CreateNSFn)(const char*, char);
typedef unsigned char (*SetDeferralFn)(Parser, unsigned char);

static void NoDeferral(Parser p)
{
  static SetDeferralFn set = NULL;
  static int looked = 0;
  if (!looked)
  {
    set = (SetDeferralFn)dlsym(RTLD_NEXT, "XML_SetReparseDeferralEnabled");
    looked = 1;
  }
  if (p && set)
  {
    set(p, 0);
  }
}

__attribute__((visibility("default"))) Parser XML_ParserCreate(const char* encoding)
{
  static CreateFn real = NULL;
  if (!real)
  {
    real = (CreateFn)dlsym(RTLD_NEXT, "XML_ParserCreate");
  }
  Parser p = real ? real(encoding) : NULL;
  NoDeferral(p);
  return p;
}

__attribute__((visibility("default"))) Parser XML_ParserCreateNS(const char* encoding, char sep)
{
  static CreateNSFn real = NULL;
  if (!real)
  {
    real = (CreateNSFn)dlsym(RTLD_NEXT, "XML_ParserCreateNS");
  }
  Parser p = real ? real(encoding, sep) : NULL;
  NoDeferral(p);
  return p;
}
