::shader_reflect::Layout {
    stages: ::shader_reflect::stage::COMPUTE,
    bindings: ::std::borrow::Cow::Borrowed(&[
        ::shader_reflect::Binding {
            set: 0,
            binding: 0,
            name: ::std::borrow::Cow::Borrowed("tlas"),
            kind: ::shader_reflect::DescriptorKind::AccelerationStructure,
            count: 1,
            stages: ::shader_reflect::stage::COMPUTE,
        },
        ::shader_reflect::Binding {
            set: 0,
            binding: 1,
            name: ::std::borrow::Cow::Borrowed("camera"),
            kind: ::shader_reflect::DescriptorKind::UniformBuffer,
            count: 1,
            stages: ::shader_reflect::stage::COMPUTE,
        },
        ::shader_reflect::Binding {
            set: 0,
            binding: 2,
            name: ::std::borrow::Cow::Borrowed("counters"),
            kind: ::shader_reflect::DescriptorKind::StorageBuffer,
            count: 1,
            stages: ::shader_reflect::stage::COMPUTE,
        },
        ::shader_reflect::Binding {
            set: 1,
            binding: 0,
            name: ::std::borrow::Cow::Borrowed("out_image"),
            kind: ::shader_reflect::DescriptorKind::StorageImage,
            count: 1,
            stages: ::shader_reflect::stage::COMPUTE,
        },
    ]),
    push_constants: ::core::option::Option::Some(::shader_reflect::PushConstants {
        stages: ::shader_reflect::stage::COMPUTE,
        size: 8,
        block: ::shader_reflect::Block {
            name: ::std::borrow::Cow::Borrowed("Push"),
            size: 8,
            members: ::std::borrow::Cow::Borrowed(&[
                ::shader_reflect::Member { name: ::std::borrow::Cow::Borrowed("sample_index"), offset: 0, size: 4, ty: ::std::borrow::Cow::Borrowed("uint") },
                ::shader_reflect::Member { name: ::std::borrow::Cow::Borrowed("t_max"), offset: 4, size: 4, ty: ::std::borrow::Cow::Borrowed("float") },
            ]),
        },
    }),
    uniform_blocks: ::std::borrow::Cow::Borrowed(&[
        ::shader_reflect::BoundBlock {
            set: 0,
            binding: 1,
            block: ::shader_reflect::Block {
                name: ::std::borrow::Cow::Borrowed("Camera"),
                size: 92,
                members: ::std::borrow::Cow::Borrowed(&[
                    ::shader_reflect::Member { name: ::std::borrow::Cow::Borrowed("origin"), offset: 0, size: 12, ty: ::std::borrow::Cow::Borrowed("vec3") },
                    ::shader_reflect::Member { name: ::std::borrow::Cow::Borrowed("exposure"), offset: 12, size: 4, ty: ::std::borrow::Cow::Borrowed("float") },
                    ::shader_reflect::Member { name: ::std::borrow::Cow::Borrowed("view_inverse"), offset: 16, size: 64, ty: ::std::borrow::Cow::Borrowed("mat4") },
                    ::shader_reflect::Member { name: ::std::borrow::Cow::Borrowed("jitter"), offset: 80, size: 8, ty: ::std::borrow::Cow::Borrowed("vec2") },
                    ::shader_reflect::Member { name: ::std::borrow::Cow::Borrowed("frame"), offset: 88, size: 4, ty: ::std::borrow::Cow::Borrowed("uint") },
                ]),
            },
        },
    ]),
    workgroup_size: [8, 8, 1],
}
