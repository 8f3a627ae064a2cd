stride_core_module(model)
