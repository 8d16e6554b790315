// A shared module that is not spheremap's image module: it lacks spheremap_image_codec.
extern "C" int spheremap_not_a_codec() { return 42; }
