// The interpreter of lowered programs (glsl/scene/interpreter.py): one shader for every graph,
// compiled once, so a change of the tree's shape draws at once while the scene's own shader
// compiles in the background. The program and its numbers are the uniform block's contents:
// instructions of two vec4 each from slot 0 (the opcode, six operands, the slot of the node's
// parameters; integers stored as floats), each node's parameters (its "frame") after them.
// The opcode picks its case through a tree of comparisons, a few switch cases at its leaves:
// llvmpipe runs a switch as a chain of tests, one per case, on every instruction.
//
// What a node step reads comes from three places: registers (sdfIP points, sdfID distances or
// materials, sdfIV field values: a float in .x), which the encoder allocates so that few are
// live at once; the node's frame, its parameters in the block from slot sdfIB on (the
// instruction's last word), of which those a field drives are in sdfIA0.. (set by the set_*
// instructions before the node's: which ones is part of the opcode; named variables, not an
// array, since llvmpipe turns every store at a computed index into branches over the whole
// array, which made a first interpreter take minutes to compile); and, for a repetition's
// search, its loop counter and last box (sdfIL, sdfIC) by nesting depth. The node cases are
// the catalogue's own templates filled with those (interpreter.py), so the maths is the
// compiled shader's.
//
// Names: SDF_I_* the sizes, sdfI* the interpreter's state; the @...@ lines are filled in by
// interpreter.py.

layout(std140) uniform SdfParams {
    vec4 sdf_params[SDF_I_SLOTS];
};

int sdfIB = 0;
@OVERRIDES@

@LIBRARY@

// map() and mapMaterial() are this one function (interpreter.py writes it twice), their
// distance registers a float or a vec4 (distance, colour), their cases the opcodes' distance
// or material texts.
// @FUNCTION
@TYPE@ @NAME@(vec3 p0) {
    vec3 sdfIP[SDF_I_POINTS];
    @TYPE@ sdfID[SDF_I_DISTANCES];
    vec3 sdfIV[SDF_I_VALUES];
    int sdfIL[SDF_I_LOOPS];
    vec2 sdfIC[SDF_I_LOOPS];
    sdfIP[0] = p0;
    int pc = 0;
    // A bound on the instructions run, so a corrupt program can never hang the GPU.
    for (int guard = 0; guard < SDF_I_MAX_RUN; guard++) {
        vec4 h = sdf_params[pc];
        vec4 g = sdf_params[pc + 1];
        int o1 = int(h.y), o2 = int(h.z), o3 = int(h.w);
        int o4 = int(g.x), o5 = int(g.y), o6 = int(g.z);
        sdfIB = int(g.w);
        pc += 2;
        int op = int(h.x);
@DISPATCH@
        if (pc < 0) return sdfID[o1];
    }
    return @FAR@;
}
// @END
