# Table data model (table.h, the contract with core/policy) and the blob format
# with its validating loader (blob.h). No heap, no exceptions.
stride_core_module(tables SOURCES src/blob.cc DEPS stride_core_common)
