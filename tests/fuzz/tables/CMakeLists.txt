# Fuzz target of the policy-table blob loader (issue 3). Seed corpus: small valid
# blobs in corpus/tables_blob_loader_fuzz/ (made with stride::dp::encode_blob).
stride_add_fuzzer(tables_blob_loader_fuzz SOURCES blob_loader_fuzz.cc LIBS stride_core_tables)
