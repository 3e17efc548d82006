# The ParaView plugin: client-server wrapping and server-manager XML for the
# FaceLinked module (built by the root driver, not a second copy) and for the
# representation module beside this file.
paraview_add_plugin(FaceLinked
  VERSION "${PROJECT_VERSION}"
  MODULES FaceLinked::FaceLinkedVTK FaceLinked::ParaViewRepresentation
  SERVER_MANAGER_XML FaceLinked.xml
  # The GUI help needs Qt at build time; the plugin works without it.
  XML_DOCUMENTATION OFF)
