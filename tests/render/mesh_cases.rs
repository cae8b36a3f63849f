//! Runs functions of `shaders/mesh.wgsl` itself (composed with its parts) on the GPU, in
//! a compute shader appended to it, for a list of cases: the lighting tests check the
//! shipped code, not a copy.

use wgpu::util::DeviceExt;

/// Appends `harness` (WGSL with a compute entry point `entry` reading the cases at
/// group 0 binding 9 and writing one `vec4<f32>` per case to binding 10) to mesh.wgsl,
/// runs it once per case with a white material (specular colour 1, shininess 16) at
/// group 1 binding 0, and returns the outputs.
pub fn run<T: bytemuck::Pod>(cases: &[T], harness: &str, entry: &str) -> Vec<[f32; 4]> {
    let gpu = vidda::render::Gpu::headless().expect("a GPU adapter");
    let device = &gpu.device;
    let mesh = vidda::render::shaders::builtin("mesh.wgsl").expect("mesh.wgsl composes");
    let source = format!("{}\n{harness}", mesh.text);
    let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
        label: Some(entry),
        source: wgpu::ShaderSource::Wgsl(source.into()),
    });
    let pipeline = device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
        label: Some(entry),
        layout: None,
        module: &module,
        entry_point: Some(entry),
        compilation_options: Default::default(),
        cache: None,
    });
    let buffer = |contents: &[u8], usage| {
        device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: None,
            contents,
            usage,
        })
    };
    let input = buffer(bytemuck::cast_slice(cases), wgpu::BufferUsages::STORAGE);
    let size = (cases.len() * 16) as u64;
    let output = buffer(
        &vec![0; size as usize],
        wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_SRC,
    );
    // Material: base colour, specular rgb + shininess 16, emissive, maps.
    let material: [f32; 16] = [
        1., 1., 1., 1., 1., 1., 1., 16., 0., 0., 0., 0., 0., 0., 0., 0.,
    ];
    let material = buffer(bytemuck::cast_slice(&material), wgpu::BufferUsages::UNIFORM);
    let readback = device.create_buffer(&wgpu::BufferDescriptor {
        label: None,
        size,
        usage: wgpu::BufferUsages::COPY_DST | wgpu::BufferUsages::MAP_READ,
        mapped_at_creation: false,
    });
    let group = |index, entries: &[(u32, &wgpu::Buffer)]| {
        let entries: Vec<_> = entries
            .iter()
            .map(|(binding, buffer)| wgpu::BindGroupEntry {
                binding: *binding,
                resource: buffer.as_entire_binding(),
            })
            .collect();
        device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: None,
            layout: &pipeline.get_bind_group_layout(index),
            entries: &entries,
        })
    };
    let io = group(0, &[(9, &input), (10, &output)]);
    let mat = group(1, &[(0, &material)]);
    let mut encoder = device.create_command_encoder(&Default::default());
    {
        let mut pass = encoder.begin_compute_pass(&Default::default());
        pass.set_pipeline(&pipeline);
        pass.set_bind_group(0, &io, &[]);
        pass.set_bind_group(1, &mat, &[]);
        pass.dispatch_workgroups(cases.len() as u32, 1, 1);
    }
    encoder.copy_buffer_to_buffer(&output, 0, &readback, 0, size);
    gpu.queue.submit([encoder.finish()]);
    readback.map_async(wgpu::MapMode::Read, .., |r| r.expect("map"));
    device
        .poll(wgpu::PollType::wait_indefinitely())
        .expect("poll");
    let data = readback.get_mapped_range(..).expect("mapped");
    bytemuck::cast_slice(&data).to_vec()
}
