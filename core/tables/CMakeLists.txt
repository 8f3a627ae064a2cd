# Table data model and (issue 3) the blob format and its validating loader.
stride_core_module(tables DEPS stride_core_common)
