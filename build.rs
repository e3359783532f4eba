fn main() {
    let c = shaderc::Compiler::new().unwrap();
    let a = c.compile_into_spirv("#version 460\nlayout(local_size_x=1) in; void main(){}", shaderc::ShaderKind::Compute, "x.comp", "main", None).unwrap();
    println!("cargo:warning=spirv words {}", a.as_binary().len());
}
