# DDS types (idlc from idl/startrack.idl) and RAII wrappers: see the dds helper.
