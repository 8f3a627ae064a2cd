// Force-included (-include) into every translation unit of every target that
// calls stride_simbody_target(): Debian's Simbody 3.7 was built without NDEBUG,
// and code that includes its headers with NDEBUG defined crashes in
// realizeTopology() (Simbody issue #701; DESIGN.md section 1).
#ifdef NDEBUG
#error "NDEBUG must not be defined in a target that includes Simbody headers (Simbody issue #701)"
#endif
